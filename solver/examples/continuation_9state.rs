//! The continuation run of `benches/continuation.rs` (9-state test system: equilibria, Hopf
//! point, 100 cycles with Floquet multipliers) as a one-shot program, to time the whole process
//! against AUTO-07p on the same model (`benches/auto07p/`).
//!
//! `cargo run --release -p solver --example continuation_9state -- [NTST]` prints the Hopf point,
//! every 25th cycle (μ, T, max |x₀|, max |x₁|, the largest
//! non-trivial multiplier's modulus |m₂|, the trivial one's error |m₁ − 1|) and the computing time.

use solver::continuation::{
    CycleSettings, EquilibriumEventKind, EquilibriumSettings, FnSystem, continue_equilibria,
    cycles_from_hopf,
};
use std::process::ExitCode;
use std::time::Instant;

#[path = "../benches/common/nine_state.rs"]
mod nine_state;
use nine_state::rhs;

fn main() -> ExitCode {
    let intervals = match std::env::args().nth(1).map(|a| a.parse::<usize>()) {
        None => 20,
        Some(Ok(n)) if n >= 2 => n,
        Some(_) => {
            eprintln!("error: NTST must be an integer >= 2");
            return ExitCode::from(2);
        }
    };
    let start = Instant::now();
    let sys = FnSystem::new(9, rhs);
    let branch = match continue_equilibria(
        &sys,
        &[0.0; 9],
        -0.5,
        (-0.5, 0.5),
        &EquilibriumSettings::default(),
    ) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("error: equilibrium branch: {e}");
            return ExitCode::from(2);
        }
    };
    let Some(hopf) = branch.events.iter().find_map(|e| match &e.kind {
        EquilibriumEventKind::Hopf(h) => Some(h.as_ref().clone()),
        _ => None,
    }) else {
        eprintln!("error: no Hopf point on the equilibrium branch");
        return ExitCode::from(2);
    };
    let settings = CycleSettings {
        intervals,
        max_points: 100,
        max_step: 0.05,
        ..Default::default()
    };
    let cycles = match cycles_from_hopf(&sys, &hopf, (-0.5, 100.0), &settings) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: cycle branch: {e}");
            return ExitCode::from(2);
        }
    };
    let elapsed = start.elapsed();
    println!(
        "Hopf: mu = {:.10e}, omega = {:.10}, T = {:.10}, l1 = {:.6e}",
        hopf.param,
        hopf.omega,
        std::f64::consts::TAU / hopf.omega,
        hopf.first_lyapunov
    );
    println!(
        "cycles: {} points, status {:?}",
        cycles.points.len(),
        cycles.status
    );
    println!(
        "  pt  mu                 T                  max|x0|            max|x1|            |m2|        |m1 - 1|"
    );
    for (k, p) in cycles.points.iter().enumerate() {
        if (k + 1) % 25 == 0 || k == 0 {
            println!(
                "{:4}  {:.12e} {:.12e} {:.12e} {:.12e} {:.5e} {:.1e}",
                k + 1,
                p.param,
                p.period,
                p.max_abs[0],
                p.max_abs[1],
                p.multipliers.get(1).map_or(f64::NAN, |m| m.norm()),
                p.trivial_multiplier_error
            );
        }
    }
    println!("time: {:.4} s", elapsed.as_secs_f64());
    if cycles.points.len() == 100 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    }
}
