//! Numerical continuation of equilibria and periodic orbits of x′ = f(x, p) in one parameter,
//! with their bifurcations (AUTO-07p's and MatCont's schemes).
//!
//! The system is any [`ParamSystem`] on dynamic vectors (n states, one parameter p); its
//! Jacobian f_x and f_p default to central differences and are overridden by models with exact
//! derivatives.
//!
//! ## Equilibria ([`continue_equilibria`])
//! Pseudo-arclength continuation (Keller) of y = (x, p) ∈ ℝⁿ⁺¹ on f(y) = 0. From a point yₖ
//! with unit tangent tₖ, the predictor is yₖ + h tₖ and the corrector is Newton on
//!
//! ```text
//!     f(x, p) = 0,    tₖ·(y − yₖ) − h = 0,
//! ```
//!
//! whose Jacobian is the bordered matrix [f_x f_p; tₖᵀ]. The new tangent solves
//! [f_x f_p; tₖᵀ] t = eₙ₊₁, normalised (so that t·tₖ > 0: the orientation is kept through
//! folds). A failed corrector halves h; below `min_step` the branch ends as failed. A corrector
//! that converges in ≤ 3 iterations grows h by 1.5 (up to `max_step`).
//!
//! At each point the eigenvalues of f_x (real Schur form of the balanced matrix) give the
//! stability (stable iff every Re λ < 0). Test functions between consecutive points:
//! - fold: the p-component ṗ of the tangent changes sign; located by Newton on
//!   f = 0, f_x v = 0, c·v = 1 in (x, p, v);
//! - branch point: det [f_x f_p; tᵀ] changes sign (it does not at a fold); located by
//!   regula falsi (Illinois) on the arclength;
//! - Hopf: the number of eigenvalues with Re λ > 0 and Im λ ≠ 0 changes; located by Newton on
//!   the standard extended system in (x, p, ω, v, w), 3n + 2 unknowns:
//!   f = 0, f_x v + ω w = 0, f_x w − ω v = 0, c·v = 1, c·w = 0 (q = v + iw, f_x q = iω q).
//!
//! ## First Lyapunov coefficient ([`HopfPoint::first_lyapunov`])
//! With A = f_x, A q = iω q, Aᵀ p = −iω p, normalised ⟨q, q⟩ = 1 and ⟨p, q⟩ = p̄ᵀq = 1
//! (MatCont's normalisation), and B, C the second and third derivatives of f as symmetric
//! multilinear forms, Kuznetsov's formula (Elements of Applied Bifurcation Theory, (3.20)):
//!
//! ```text
//!   l₁ = Re[ ⟨p, C(q,q,q̄)⟩ − 2⟨p, B(q, A⁻¹B(q,q̄))⟩ + ⟨p, B(q̄, (2iωI − A)⁻¹B(q,q))⟩ ] / (2ω).
//! ```
//!
//! In the coordinate z = ⟨p, x − x*⟩ the normal form is ż = (α + iω) z + c₁ z|z|² with
//! l₁ = Re c₁/ω: l₁ < 0 supercritical (stable cycles), l₁ > 0 subcritical. B and C are mixed
//! central differences of f on unit directions with steps h₂ = ε^{1/4} ≈ 1.2e-4 and
//! h₃ = ε^{1/5} ≈ 7.4e-4 (times max(1, ‖x‖)): truncation O(h²), rounding O(ε‖A‖/h) and
//! O(ε‖A‖/h²) relative (f(x*) = 0, so the values differenced are of size ‖A‖h). l₁ is
//! computed with h and 2h and Richardson-extrapolated, l₁ = (4 l₁(h) − l₁(2h))/3, which removes
//! the h² term; |l₁(h) − l₁(2h)|/3 (the correction) is reported as its error, and
//! |l₁| ≤ 10 times that is [`Criticality::Degenerate`]. The adjoint p is the null vector of
//! Aᵀ + iωI (a right singular vector, like q). The transversality
//! d Re λ/dp = Re⟨p, (dA/dp) q⟩ along the branch is reported too.
//!
//! ## Periodic orbits ([`continue_cycles`], [`cycles_from_hopf`], [`periodic_orbit`])
//! Orthogonal collocation as in AUTO: time scaled to τ ∈ [0, 1], x′(τ) = T f(x, p); NTST
//! uniform intervals, on each a polynomial of degree NCOL (default 4) given by its values at
//! NCOL + 1 equally spaced nodes (continuous across intervals, x(1) = x(0) built in), and the
//! equation imposed at the NCOL Gauss–Legendre points of each interval. Unknowns: the node
//! values, T and p. Added equations: the integral phase condition ∫₀¹ x(τ)·x′ₖ(τ) dτ = 0
//! against the previous orbit xₖ (Gauss quadrature, exact for these polynomials), and the
//! pseudo-arclength condition in the inner product
//! ⟨u, v⟩ = (1/(NTST·NCOL)) Σ_nodes x·y + T_u T_v + p_u p_v.
//! Newton's matrix is condensed interval by interval as in AUTO: the interior nodes of each
//! interval are eliminated with its own m·n × m·n block, leaving NTST·n + 2 unknowns (the
//! mesh values, T, p), solved densely. Every `adapt_every` steps the mesh is moved to
//! equidistribute |x^{(m+1)}|^{1/(m+1)} (estimated from the jumps of the piecewise-constant
//! m-th derivative between intervals), and the last orbit and its tangent are interpolated
//! onto the new mesh.
//!
//! Floquet multipliers: the linearised collocation equations of one interval j relate its
//! nodes; eliminating the interior nodes gives δx(τⱼ₊₁) = Mⱼ δx(τⱼ), and the monodromy
//! matrix is M = M_{NTST−1} ⋯ M₀. Its eigenvalues are the multipliers; the one nearest 1 is
//! the trivial multiplier, whose error |μ₁ − 1| is reported with every point. Stability is
//! declared only if that error is below `trivial_multiplier_tolerance`.
//!
//! Cycle bifurcations between consecutive points: fold of cycles (ṗ of the tangent changes
//! sign), period doubling (the number of real multipliers < −1 changes), torus (the number of
//! complex multipliers with |μ| > 1 changes); each located by regula falsi on the arclength
//! from the previous point, with test functions ṗ, |μ| − 1 of the real negative multiplier
//! nearest −1, |μ| − 1 of the complex multiplier nearest the unit circle.
//!
//! A branch from a Hopf point starts at x* + 2|z| Re(q e^{2πiτ}), T = 2π/ω,
//! p = p* + Δp, with |z| = amplitude/2 and Δp = −|z|² ω l₁/(d Re λ/dp) from the normal form
//! (Δp = 0 when l₁ is degenerate); the first point is corrected by pseudo-arclength from the
//! Hopf point along the secant, so a vertical branch (l₁ = 0) is followed too.
//!
//! ## Hopf curves in two parameters ([`continue_hopf_curve`])
//! The extended system above with q free as well: unknowns z = (x, p, q, ω, v, w), 3n + 3;
//! the normalisation is qₖᴴq = ‖qₖ‖² against the previous point (two real equations), plus the
//! pseudo-arclength condition in z. l₁ is computed at every point; a sign change between two
//! points with resolved criticality is reported as a generalised Hopf (Bautin) point, and
//! ω → 0 (a Bogdanov–Takens point) ends the curve as failed.

//! ## Example
//! The Hopf normal form ẋ = μx − 2y − (x² + y²)x, ẏ = 2x + μy − (x² + y²)y: a supercritical
//! Hopf point at μ = 0 with ω = 2, and stable cycles of radius √μ and period π.
//!
//! ```
//! use solver::continuation::{
//!     CycleSettings, CycleStability, Criticality, EquilibriumEventKind, FnSystem,
//!     continue_equilibria, cycles_from_hopf,
//! };
//!
//! let sys = FnSystem::new(2, |x: &[f64], mu: f64, out: &mut [f64]| {
//!     let r2 = x[0] * x[0] + x[1] * x[1];
//!     out[0] = mu * x[0] - 2.0 * x[1] - r2 * x[0];
//!     out[1] = 2.0 * x[0] + mu * x[1] - r2 * x[1];
//! });
//! let branch = continue_equilibria(&sys, &[0.0, 0.0], -0.5, (-0.5, 0.5), &Default::default())?;
//! let hopf = branch
//!     .events
//!     .iter()
//!     .find_map(|e| match &e.kind {
//!         EquilibriumEventKind::Hopf(h) => Some(h.as_ref().clone()),
//!         _ => None,
//!     })
//!     .expect("one Hopf point");
//! assert!(hopf.param.abs() < 1e-9 && (hopf.omega - 2.0).abs() < 1e-9);
//! assert_eq!(hopf.criticality, Criticality::Supercritical);
//!
//! let settings = CycleSettings { max_points: 20, ..Default::default() };
//! let cycles = cycles_from_hopf(&sys, &hopf, (-0.5, 0.5), &settings)?;
//! for pt in &cycles.points {
//!     assert!((pt.max_abs[0] - pt.param.sqrt()).abs() < 1e-7);
//!     assert!((pt.period - std::f64::consts::PI).abs() < 1e-7);
//!     assert_eq!(pt.stability, CycleStability::Stable);
//! }
//! # Ok::<(), solver::ContinuationError>(())
//! ```

mod collocation;
mod cycles;
mod equilibria;
mod error;
mod hopf;
mod hopf_curve;
mod linalg;
mod system;

pub use cycles::{
    CycleBifurcation, CycleBifurcationKind, CycleBranch, CyclePoint, CycleSettings, CycleStability,
    continue_cycles, cycles_from_hopf, periodic_orbit,
};
pub use equilibria::{
    BranchStatus, EquilibriumBranch, EquilibriumEvent, EquilibriumEventKind, EquilibriumPoint,
    EquilibriumSettings, Location, continue_equilibria,
};
pub use error::{ContinuationError, Stage};
pub use hopf::{Criticality, HopfPoint, HopfSettings, locate_hopf};
pub use hopf_curve::{
    BautinPoint, HopfCurve, HopfCurvePoint, HopfCurveSettings, TwoParamSystem, continue_hopf_curve,
};
pub use system::{FIRST_DERIVATIVE_STEP, FnSystem, ParamSystem};
