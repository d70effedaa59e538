//! Exact propagation of a linear time-invariant system x′ = A x: x(t) = e^{At} x₀.
//!
//! ## Balancing
//! A is first balanced by a diagonal similarity of powers of two (Parlett–Reinsch, as in
//! nalgebra): B = D⁻¹ A D, z = D⁻¹ x. This is exact in floating point and brings ‖B‖₁ close to
//! the spectral radius ρ(A) (the gear's rows mix stiffnesses of order 10⁶ with unit kinematic
//! entries, so ‖A‖ itself can exceed ρ(A) by orders of magnitude). All propagation is done on z.
//!
//! ## Grid
//! The window [0, T] is split into n equal steps h = T/n with n = ⌈T ν / θ_max⌉, ν = ‖B‖₁, so
//! that θ = ‖B h‖₁ ≤ θ_max (default 1). Since ρ(A) = ρ(B) ≤ ‖B‖₁, the step is chosen from an upper
//! bound of the spectral radius: no mode turns by more than θ_max radians (nor decays by more
//! than e^{θ_max}) within a step, which keeps at most one extremum of each mode per step (see
//! the metrics module for why that matters). A `max_step` setting caps h further.
//!
//! ## Between grid points
//! Φ = e^{Bh} is computed once by a Paterson–Stockmeyer Taylor polynomial on the stack
//! (the private `expm` module; ‖Bh‖₁ ≤ θ_max needs no scaling at the default θ_max = 1), and the grid
//! states are z_{k+1} = Φ z_k. Inside a step, z(t_k + τ) = e^{Bτ} z_k = Σ_{j≤m} (Bτ)ʲ/j! z_k,
//! a Taylor series truncated at the smallest m with θ^{m+1}/(m+1)! · e^θ ≤ ε/4 (ε the machine
//! epsilon): the neglected tail is below round-off, so the in-step solution is exact to
//! round-off and events located on it are too (m = 18 for θ = 1).
//!
//! For an output y = c·x = (Dc)·z the polynomial in θ = τ/h on step k is
//! y(t_k + θh) = Σⱼ (wⱼ·z_k) θʲ with wⱼ = (Bh)ᵀ wⱼ₋₁ / j, w₀ = Dc: m + 1 dot products per step.
//! The derivative y′ = c·A x is exact as well.
//!
//! The metrics' step loop needs only y, dy/dθ and d²y/dθ² at the grid points; it takes them in
//! blocks of 8 steps from the block's start state, (wⱼ Φⁱ)·z_K for i = 1 … 8, and steps
//! z_{K+1} = Φ⁸ z_K (3N + N²/8 products per step instead of N² + 3N); a step's state, when its
//! polynomial is needed, is Φⁱ z_K.
//!
//! Nothing here decomposes A: a defective or nearly defective A (a Jordan block, a double
//! root split by round-off) is no special case for the exact path, which is why the metrics
//! use it and need no fallback. (The modal evaluator of [`crate::modal`], which sums
//! eigenvector terms, falls back to this propagator when its eigenvector matrix is
//! ill-conditioned.)
//!
//! Eigenvalues, natural frequencies and damping ratios of A are in [`crate::stability`].

use nalgebra::{SMatrix, SVector};

use crate::error::{SolverError, check_finite, check_initial_state, check_matrix_finite};
use crate::expm::taylor_degree;
use crate::integrate::{DenseOutput, check_time};
use crate::kernel::{cols_times, mat_mul};
use crate::poly::{Fast, MAX_COEFFS, OutputSegment, StepEnd, StepSink};

/// Settings of exact propagation; build them with [`ExactSettings::builder`].
///
/// Defaults: `max_step_norm` θ_max = 1 (‖B h‖₁ per step), `max_step` unbounded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExactSettings {
    max_step_norm: f64,
    max_step: f64,
}

impl Default for ExactSettings {
    fn default() -> Self {
        Self {
            max_step_norm: 1.0,
            max_step: f64::INFINITY,
        }
    }
}

/// Largest allowed θ_max: beyond it the Taylor degree exceeds [`MAX_COEFFS`].
pub const MAX_STEP_NORM: f64 = 4.0;

impl ExactSettings {
    /// A builder starting from the defaults.
    pub fn builder() -> ExactSettingsBuilder {
        ExactSettingsBuilder {
            settings: Self::default(),
        }
    }

    /// θ_max: the largest ‖B h‖₁ of a step.
    pub fn max_step_norm(&self) -> f64 {
        self.max_step_norm
    }

    /// The largest step, s.
    pub fn max_step(&self) -> f64 {
        self.max_step
    }

    /// Checks the fields.
    pub fn validate(&self) -> Result<(), SolverError> {
        if !(self.max_step_norm > 0.0 && self.max_step_norm <= MAX_STEP_NORM) {
            return Err(SolverError::InvalidSetting {
                name: "max_step_norm",
                value: self.max_step_norm,
                reason: "must be in (0, 4]",
            });
        }
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return Err(SolverError::InvalidSetting {
                name: "max_step",
                value: self.max_step,
                reason: "must be positive (infinity allowed)",
            });
        }
        Ok(())
    }
}

/// Builder of [`ExactSettings`]; [`ExactSettingsBuilder::build`] validates.
#[derive(Debug, Clone, Copy)]
pub struct ExactSettingsBuilder {
    settings: ExactSettings,
}

impl ExactSettingsBuilder {
    /// θ_max, the largest ‖B h‖₁ per step, in (0, 4] (default 1).
    pub fn max_step_norm(mut self, v: f64) -> Self {
        self.settings.max_step_norm = v;
        self
    }
    /// The largest step in seconds (default unbounded).
    pub fn max_step(mut self, v: f64) -> Self {
        self.settings.max_step = v;
        self
    }
    /// Validates and returns the settings.
    pub fn build(self) -> Result<ExactSettings, SolverError> {
        self.settings.validate()?;
        Ok(self.settings)
    }
}

/// The precomputed exact propagator of x′ = A x over a window [0, T]: balancing, grid, Φ and the
/// Taylor degree. Build it once per matrix; propagating an initial state then costs one N×N
/// product per step.
#[derive(Debug, Clone, PartialEq)]
pub struct ExactPropagator<const N: usize> {
    a: SMatrix<f64, N, N>,
    b: SMatrix<f64, N, N>,
    d: SVector<f64, N>,
    phi: SMatrix<f64, N, N>,
    window: f64,
    h: f64,
    n_steps: usize,
    degree: usize,
}

impl<const N: usize> ExactPropagator<N> {
    /// Prepares propagation of x′ = A x over [0, window].
    ///
    /// Errors: a non-finite entry of A, a window that is not finite and positive, invalid
    /// settings, or a Φ that overflows.
    pub fn new(
        a: &SMatrix<f64, N, N>,
        window: f64,
        settings: &ExactSettings,
    ) -> Result<Self, SolverError> {
        settings.validate()?;
        if N == 0 {
            return Err(SolverError::InvalidSetting {
                name: "state dimension N",
                value: 0.0,
                reason: "a system needs at least one state",
            });
        }
        check_matrix_finite(a)?;
        check_finite("window", window)?;
        if window <= 0.0 {
            return Err(SolverError::InvalidRange {
                name: "window [0, T]",
                lo: 0.0,
                hi: window,
            });
        }
        // The guard's checks (crate::guard::check_exact_steps) on the one balanced B that is
        // then propagated: the scale check first, so that balancing terminates.
        crate::guard::check_matrix_scale(a)?;
        let mut b = *a;
        let d = nalgebra::linalg::balancing::balance_parlett_reinsch(&mut b);
        let norm = crate::guard::norm_1(&b);
        let by_norm = crate::guard::check_step_count(norm, window, settings.max_step_norm)?;
        let by_step = (window / settings.max_step).ceil();
        let n = by_norm.max(by_step).max(1.0);
        if n > 1e8 {
            return Err(SolverError::InvalidSetting {
                name: "window",
                value: window,
                reason: "needs more than 10^8 exact steps; the spectral radius of A is too large",
            });
        }
        let n_steps = n as usize;
        let h = window / n;
        let phi = crate::expm::expm(&(b * h));
        if let Some(i) = phi.iter().position(|v| !v.is_finite()) {
            return Err(SolverError::NonFiniteState {
                t: h,
                index: i % N.max(1),
            });
        }
        Ok(Self {
            a: *a,
            b,
            d,
            phi,
            window,
            h,
            n_steps,
            degree: taylor_degree(norm * h),
        })
    }

    /// [`Self::new`] with the state matrix of a linear model.
    pub fn from_model<M: crate::LinearModel<N> + ?Sized>(
        model: &M,
        window: f64,
        settings: &ExactSettings,
    ) -> Result<Self, SolverError> {
        Self::new(&model.state_matrix(), window, settings)
    }

    /// The state matrix A.
    pub fn state_matrix(&self) -> &SMatrix<f64, N, N> {
        &self.a
    }

    /// The window end T, s.
    pub fn window(&self) -> f64 {
        self.window
    }

    /// The grid step h, s.
    pub fn step(&self) -> f64 {
        self.h
    }

    /// The number of grid steps n (h = T/n).
    pub fn steps(&self) -> usize {
        self.n_steps
    }

    /// The Taylor degree m used inside a step.
    pub fn taylor_degree(&self) -> usize {
        self.degree
    }

    /// The rows wⱼ (j ≤ m) with y(t_k + θh) = Σⱼ (wⱼ·z_k) θʲ for the output y = c·x.
    /// (Always inlined: built in the caller's frame, not copied there.)
    #[inline(always)]
    pub(crate) fn output_rows(&self, weights: &SVector<f64, N>) -> OutputRows<N> {
        let mut w = SVector::<f64, N>::zeros();
        let mut rows = OutputRows {
            w: [[0.0; N]; MAX_COEFFS],
            len: self.degree + 1,
        };
        // (Bh)ᵀ as column-major columns, for the kernel: column i is row i of Bh.
        let bth = (self.b.transpose() * self.h).data.0;
        for j in 0..rows.len {
            w = if j == 0 {
                weights.component_mul(&self.d)
            } else {
                SVector::from(cols_times(&bth, &w.data.0[0])) / j as f64
            };
            rows.w[j].copy_from_slice(w.as_slice());
        }
        rows
    }

    /// z₀ = D⁻¹ x₀ after checking x₀.
    fn balanced_initial(&self, x0: &SVector<f64, N>) -> Result<SVector<f64, N>, SolverError> {
        check_initial_state(x0)?;
        Ok(x0.component_div(&self.d))
    }

    /// Streams the output y = c·x of every step, as polynomials in θ, to `on_segment`, in time
    /// order. Allocates nothing.
    pub fn run_output<F: FnMut(&OutputSegment)>(
        &self,
        x0: &SVector<f64, N>,
        weights: &SVector<f64, N>,
        mut on_segment: F,
    ) -> Result<(), SolverError> {
        if let Some(index) = crate::error::first_non_finite(weights) {
            return Err(SolverError::NonFiniteParameter {
                name: "output weights",
                value: weights[index],
            });
        }
        let mut z = self.balanced_initial(x0)?;
        let w = self.output_rows(weights);
        let len = self.degree + 1;
        for k in 0..self.n_steps {
            on_segment(&OutputSegment::from_array(
                k as f64 * self.h,
                self.h,
                w.coeffs(&z),
                len,
            ));
            z = self.phi * z;
            if let Some(index) = crate::error::first_non_finite(&z) {
                return Err(SolverError::NonFiniteState {
                    t: (k + 1) as f64 * self.h,
                    index,
                });
            }
        }
        Ok(())
    }

    /// The metrics' fast path: per step, y, dy/dθ, d²y/dθ² at both ends (in blocks, see the
    /// module docs) to [`StepSink::fast`], and the step's full polynomial to
    /// [`StepSink::located`] only where the sink asks for it. The polynomial of the last step
    /// the sink asked to keep is returned (the metrics' pending band exit). Allocates nothing.
    pub(crate) fn run_output_lazy<S: StepSink>(
        &self,
        x0: &SVector<f64, N>,
        weights: &SVector<f64, N>,
        on_step: &mut S,
    ) -> Result<Option<OutputSegment>, SolverError> {
        if let Some(index) = crate::error::first_non_finite(weights) {
            return Err(SolverError::NonFiniteParameter {
                name: "output weights",
                value: weights[index],
            });
        }
        let z0 = self.balanced_initial(x0)?;
        let w = self.output_rows(weights);
        let len = self.degree + 1;
        let blocks = BlockRows::new(&self.phi, &w);
        let phi: &[[f64; N]; N] = &self.phi.data.0;
        // z at fine step i of a block from its start z_K: i products by Φ (only where a
        // polynomial is built).
        let fine_state = |zk: &[f64; N], i: usize| {
            let mut z = *zk;
            for _ in 0..i {
                z = cols_times(phi, &z);
            }
            z
        };
        let mut zk: [f64; N] = z0.data.0[0];
        let mut start = w.ends(&zk);
        let mut kept: Option<(usize, [f64; N], usize)> = None;
        let mut k = 0;
        while k < self.n_steps {
            let vals = blocks.ends(&zk);
            let in_block = BLOCK_STEPS.min(self.n_steps - k);
            // A non-finite state makes every end value NaN (0 · ∞ is NaN too), so one test
            // per block suffices; the state entry is then found for the message.
            if !vals[..in_block].iter().flatten().sum::<f64>().is_finite() {
                for (i, v) in vals[..in_block].iter().enumerate() {
                    let z = fine_state(&zk, i + 1);
                    if !(v[0] + v[1] + v[2]).is_finite()
                        && let Some(index) = z.iter().position(|v| !v.is_finite())
                    {
                        return Err(SolverError::NonFiniteState {
                            t: (k + i + 1) as f64 * self.h,
                            index,
                        });
                    }
                }
            }
            // The latest fine state formed in this block (steps needing a polynomial come in
            // time order, so each block forms at most 7 of them).
            let mut cached = (0, zk);
            for (i, v) in vals[..in_block].iter().enumerate() {
                let end = StepEnd {
                    y: v[0],
                    dy: v[1],
                    ddy: 2.0 * v[2],
                };
                // Through i64: the same value, without the unsigned conversion's branches.
                let t0 = (k + i) as i64 as f64 * self.h;
                let keep = match on_step.fast(t0, self.h, start, end) {
                    Fast::Done => false,
                    Fast::Keep => true,
                    Fast::Locate => {
                        cached = (i, fine_state(&cached.1, i - cached.0));
                        let z = cached.1;
                        let poly = || OutputSegment::from_array(t0, self.h, w.coeffs_of(&z), len);
                        on_step.located(t0, self.h, start, end, &poly)
                    }
                };
                if keep {
                    kept = Some((k, zk, i));
                }
                start = end;
            }
            k += in_block;
            if k < self.n_steps {
                zk = cols_times(&blocks.phi_block, &zk);
                // The next block's start is a grid state too: report it at its own time.
                if !zk.iter().sum::<f64>().is_finite()
                    && let Some(index) = zk.iter().position(|v| !v.is_finite())
                {
                    return Err(SolverError::NonFiniteState {
                        t: k as f64 * self.h,
                        index,
                    });
                }
            }
        }
        Ok(kept.map(|(k, zk, i)| {
            let z = fine_state(&zk, i);
            OutputSegment::from_array((k + i) as i64 as f64 * self.h, self.h, w.coeffs_of(&z), len)
        }))
    }

    /// Propagates x₀ over the window and keeps the grid states, for evaluation at any time.
    pub fn propagate(&self, x0: &SVector<f64, N>) -> Result<ExactTrajectory<N>, SolverError> {
        let mut z = self.balanced_initial(x0)?;
        let mut states = Vec::with_capacity(self.n_steps + 1);
        states.push(z);
        for k in 0..self.n_steps {
            z = self.phi * z;
            if let Some(index) = crate::error::first_non_finite(&z) {
                return Err(SolverError::NonFiniteState {
                    t: (k + 1) as f64 * self.h,
                    index,
                });
            }
            states.push(z);
        }
        Ok(ExactTrajectory {
            prop: self.clone(),
            states,
        })
    }

    /// e^{Bτ} z by the truncated Taylor series (Horner form), for 0 ≤ τ ≤ h.
    fn taylor_apply(&self, z: &SVector<f64, N>, tau: f64) -> SVector<f64, N> {
        let mut r = *z;
        for j in (1..=self.degree).rev() {
            r = z + (self.b * r) * (tau / j as f64);
        }
        r
    }
}

/// The output rows wⱼ of y(t_k + θh) = Σⱼ (wⱼ·z_k) θʲ, as plain arrays for a tight dot-product
/// loop.
#[derive(Debug, Clone)]
pub(crate) struct OutputRows<const N: usize> {
    w: [[f64; N]; MAX_COEFFS],
    len: usize,
}

impl<const N: usize> OutputRows<N> {
    /// The polynomial coefficients (wⱼ·z) for j < len; zero beyond.
    #[inline]
    pub(crate) fn coeffs(&self, z: &SVector<f64, N>) -> [f64; MAX_COEFFS] {
        self.coeffs_of(&z.data.0[0])
    }

    /// [`Self::coeffs`] of a plain array.
    #[inline]
    pub(crate) fn coeffs_of(&self, z: &[f64; N]) -> [f64; MAX_COEFFS] {
        let mut c = [0.0; MAX_COEFFS];
        for (cj, row) in c[..self.len].iter_mut().zip(&self.w[..self.len]) {
            // Two partial sums halve the dependency chain of the N products.
            let (mut even, mut odd) = (0.0, 0.0);
            let mut i = 0;
            while i + 1 < N {
                even += row[i] * z[i];
                odd += row[i + 1] * z[i + 1];
                i += 2;
            }
            if i < N {
                even += row[i] * z[i];
            }
            *cj = even + odd;
        }
        c
    }

    /// y, dy/dθ and d²y/dθ² = (w₀·z, w₁·z, 2 w₂·z) at a grid point.
    #[inline]
    pub(crate) fn ends(&self, z: &[f64; N]) -> StepEnd {
        let [r0, r1, r2] = [&self.w[0], &self.w[1], &self.w[2]];
        let (mut y, mut dy, mut half_ddy) = (0.0, 0.0, 0.0);
        for i in 0..N {
            y += r0[i] * z[i];
            dy += r1[i] * z[i];
            half_ddy += r2[i] * z[i];
        }
        StepEnd {
            y,
            dy,
            ddy: 2.0 * half_ddy,
        }
    }
}

/// Grid steps per block of the metrics' step loop ([`BlockRows`]); a power of two, so that
/// Φ^BLOCK_STEPS is formed by squarings.
const BLOCK_STEPS: usize = 8;
const _: () = assert!(BLOCK_STEPS.is_power_of_two());

/// The metrics' step loop in blocks of [`BLOCK_STEPS`] grid steps: from the state z_K at a
/// block's start, the end values at its fine points are (w_r Φⁱ)·z_K (r = 0, 1, 2 for y,
/// dy/dθ, ½ d²y/dθ²; i = 1 … 8), and the next block starts at Φ⁸ z_K. Per grid step that is
/// 3N + N²/8 products instead of the N² + 3N of stepping by Φ, with the same values up to
/// round-off (the rows and Φ⁸ are formed once per propagator run).
struct BlockRows<const N: usize> {
    /// Column j holds (w_r Φⁱ)_j for i = 1 … 8, r = 0, 1, 2 at `cols[j][3(i − 1) + r]`: one
    /// contiguous axpy of length 3 · 8 per state.
    cols: [[f64; 3 * BLOCK_STEPS]; N],
    /// Φ⁸, column-major.
    phi_block: [[f64; N]; N],
}

impl<const N: usize> BlockRows<N> {
    #[inline(always)]
    fn new(phi: &SMatrix<f64, N, N>, w: &OutputRows<N>) -> Self {
        let mut cols = [[0.0; 3 * BLOCK_STEPS]; N];
        let phi_t = phi.transpose().data.0;
        for r in 0..3 {
            // Row vector w_r Φⁱ, advanced by one product with Φ per i.
            let mut row = w.w[r];
            for i in 0..BLOCK_STEPS {
                row = cols_times(&phi_t, &row);
                for (j, col) in cols.iter_mut().enumerate() {
                    col[3 * i + r] = row[j];
                }
            }
        }
        let mut p = phi.data.0;
        for _ in 0..BLOCK_STEPS.trailing_zeros() {
            p = mat_mul(&p, &p);
        }
        Self { cols, phi_block: p }
    }

    /// [y, dy/dθ, ½ d²y/dθ²] at the block's fine points i = 1 … 8 from its start state.
    #[inline]
    fn ends(&self, zk: &[f64; N]) -> [[f64; 3]; BLOCK_STEPS] {
        let v = cols_times(&self.cols, zk);
        std::array::from_fn(|i| [v[3 * i], v[3 * i + 1], v[3 * i + 2]])
    }
}

/// Propagates x′ = A x exactly from x(0) = x₀ over [0, window] with the given settings.
pub fn propagate_exact<const N: usize>(
    a: &SMatrix<f64, N, N>,
    x0: &SVector<f64, N>,
    window: f64,
    settings: &ExactSettings,
) -> Result<ExactTrajectory<N>, SolverError> {
    ExactPropagator::new(a, window, settings)?.propagate(x0)
}

/// The exact solution of x′ = A x on [0, T], evaluable at any t in it (time starts at 0).
#[derive(Debug, Clone, PartialEq)]
pub struct ExactTrajectory<const N: usize> {
    prop: ExactPropagator<N>,
    /// Balanced grid states z_k = D⁻¹ x(k h), k = 0..=n.
    states: Vec<SVector<f64, N>>,
}

impl<const N: usize> ExactTrajectory<N> {
    /// The propagator (grid, Taylor degree) this trajectory was computed with.
    pub fn propagator(&self) -> &ExactPropagator<N> {
        &self.prop
    }

    /// The state at grid point k (t = k h), k ≤ n.
    pub fn grid_state(&self, k: usize) -> Option<SVector<f64, N>> {
        self.states.get(k).map(|z| z.component_mul(&self.prop.d))
    }

    /// Balanced state z(t).
    fn balanced_state(&self, t: f64) -> Result<SVector<f64, N>, SolverError> {
        check_time(t, 0.0, self.prop.window)?;
        let k = ((t / self.prop.h).floor() as usize).min(self.prop.n_steps - 1);
        let tau = t - k as f64 * self.prop.h;
        Ok(self.prop.taylor_apply(&self.states[k], tau))
    }
}

impl<const N: usize> DenseOutput<N> for ExactTrajectory<N> {
    fn t_start(&self) -> f64 {
        0.0
    }

    fn t_end(&self) -> f64 {
        self.prop.window
    }

    fn state(&self, t: f64) -> Result<SVector<f64, N>, SolverError> {
        Ok(self.balanced_state(t)?.component_mul(&self.prop.d))
    }

    /// x′(t) = A x(t), exactly.
    fn derivative(&self, t: f64) -> Result<SVector<f64, N>, SolverError> {
        let z = self.balanced_state(t)?;
        Ok((self.prop.b * z).component_mul(&self.prop.d))
    }

    fn visit_output_segments(
        &self,
        weights: &SVector<f64, N>,
        visit: &mut dyn FnMut(&OutputSegment),
    ) {
        let w = self.prop.output_rows(weights);
        let len = self.prop.degree + 1;
        for (k, z) in self.states[..self.prop.n_steps].iter().enumerate() {
            visit(&OutputSegment::from_array(
                k as f64 * self.prop.h,
                self.prop.h,
                w.coeffs(z),
                len,
            ));
        }
    }
}
