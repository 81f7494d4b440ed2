//! Limits on the work and memory a command may take, checked before anything runs.
//!
//! Every input that sets an amount of work or memory (a scenario's duration and output
//! interval, `--rk4-step`, the speed range and deceleration of `stability --nonlinear`, the
//! case count of `batch`, `track --step`) is turned into an estimate of what it costs
//! (samples, steps, rows, cases, bytes) and compared with a stated limit ([`Limit`]) before any
//! output folder exists. Beyond it the command is refused as bad input (exit 2) with the
//! estimate, the limit and the way to lift it: the one option `--allow-large`, accepted by
//! every subcommand, which lifts every limit here by [`LIFTED_FACTOR`] (a million) and no
//! further; an estimate beyond that (or one that is not a finite number) is refused in any
//! case, as no machine could hold or finish it.
//!
//! The variable-step solvers get a limit of the same kind while they run: more than
//! [`MAX_STEPS_PER_SECOND`] steps per simulated second (after the first
//! [`STEP_RATE_GRACE`] steps) stops the run as a solver failure (exit 3) with the results up to
//! there, the time, the mode and the stiffest state, instead of creeping on; `--allow-large`
//! lifts that one too.
//!
//! Limits inside the model files' own formats (the geometry table's 200 000 rows, the contact
//! search's samples) are stated with them and lifted by the file's own fields (a larger step).

use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::CliError;

static ALLOW_LARGE: AtomicBool = AtomicBool::new(false);

/// Factor by which `--allow-large` lifts every limit.
pub const LIFTED_FACTOR: f64 = 1e6;

/// Samples of a run's time history (duration over output interval, plus the finer sampling
/// after events): 200 000, a 1000 s run at the default 5 ms. A baseline car's sample holds
/// about 450 values (states and output channels), kept twice while the outputs are evaluated:
/// about 7 KB, so the limit is about 1.5 GB of memory.
pub const MAX_SAMPLES: Limit = Limit {
    name: "samples of the time history",
    value: 200_000.0,
};

/// Simulated time of one run (s): 1000 s, about 13 km at the baseline speed and, with CVODE
/// on a baseline car, about a minute of wall time.
pub const MAX_DURATION: Limit = Limit {
    name: "seconds of simulated time",
    value: 1000.0,
};

/// Fixed steps of one RK4 run: 10 million (about 40 million evaluations of the model, several
/// minutes on a baseline car).
pub const MAX_RK4_STEPS: Limit = Limit {
    name: "RK4 steps",
    value: 1e7,
};

/// Cases of one `dycurv batch` (models x scenarios x `--vary` combinations): 20 000 (the
/// up-front check builds each, about 3 ms a case on two cores; each runs 15 ms or more).
pub const MAX_CASES: Limit = Limit {
    name: "batch cases",
    value: 20_000.0,
};

/// Rows of `dycurv track`'s table: 2 million (a 2000 km track at 1 m).
pub const MAX_TRACK_ROWS: Limit = Limit {
    name: "rows of the track table",
    value: 2e6,
};

/// Steps per simulated second beyond which a variable-step solver is stopped (a mean step
/// below 50 us): 20 000. The shipped runs take 40 (the 2.5 degree entry) to 620 (the
/// irregular entry, 225 contact events) steps per second with CVODE at `rtol` 1e-6; a tread
/// `f33` raised 1e5 times made CVODE creep at 165 000 (6 us steps, 0.6 s in 21 s of wall
/// time), and is now stopped after about 4 s.
pub const MAX_STEPS_PER_SECOND: f64 = 2e4;

/// Steps a variable-step solver may take before [`MAX_STEPS_PER_SECOND`] is checked (start-up
/// and a first impact take many short steps).
pub const STEP_RATE_GRACE: u64 = 20_000;

/// One limit: what it counts and its value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    /// What is counted, e.g. `"RK4 steps"`.
    pub name: &'static str,
    /// The limit without `--allow-large`.
    pub value: f64,
}

/// Sets whether `--allow-large` was given (once, by `main`, for the whole process).
pub fn set_allow_large(on: bool) {
    ALLOW_LARGE.store(on, Ordering::Relaxed);
}

/// Whether `--allow-large` was given.
pub fn allow_large() -> bool {
    ALLOW_LARGE.load(Ordering::Relaxed)
}

/// The limit in force: [`Limit::value`], or that times [`LIFTED_FACTOR`] with `--allow-large`.
pub fn in_force(limit: Limit) -> f64 {
    if allow_large() {
        limit.value * LIFTED_FACTOR
    } else {
        limit.value
    }
}

/// The variable-step solvers' step-rate limit in force (steps per simulated second):
/// [`MAX_STEPS_PER_SECOND`], lifted by [`LIFTED_FACTOR`] with `--allow-large`.
pub fn steps_per_second() -> f64 {
    if allow_large() {
        MAX_STEPS_PER_SECOND * LIFTED_FACTOR
    } else {
        MAX_STEPS_PER_SECOND
    }
}

/// Checks `estimate` of `limit` for `origin` (the field or option that sets it, e.g.
/// `"scenario.duration"` or `"--rk4-step"`), `how` saying how the estimate was formed. A bad
/// input error (exit 2) naming all of it and `--allow-large` when the estimate is above the
/// limit in force.
pub fn check(limit: Limit, estimate: f64, origin: &str, how: &str) -> Result<(), CliError> {
    let lim = in_force(limit);
    if estimate.is_finite() && estimate <= lim {
        return Ok(());
    }
    let lift = if allow_large() {
        format!(
            "that is beyond even --allow-large's limit of {lim:.3e} (the limit of {:.3e} times \
             {LIFTED_FACTOR:e}): no machine would hold or finish it",
            limit.value
        )
    } else {
        format!(
            "above the limit of {lim:.3e}; pass --allow-large to raise every limit {LIFTED_FACTOR:e} \
             times (README, \"Exit codes\": limits)"
        )
    };
    Err(CliError::Limit {
        origin: origin.to_string(),
        message: format!("{how}: about {estimate:.3e} {}, {lift}", limit.name),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_above_the_limit_are_refused_naming_origin_and_option() {
        assert!(check(MAX_RK4_STEPS, 1e6, "--rk4-step", "9 s at 9 us").is_ok());
        let e = check(MAX_RK4_STEPS, 9e12, "--rk4-step", "9 s at 1e-12 s").unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let m = e.to_string();
        assert!(
            m.contains("--rk4-step") && m.contains("--allow-large"),
            "{m}"
        );
        assert!(m.contains("9.000e12 RK4 steps"), "{m}");
        assert!(check(MAX_RK4_STEPS, f64::INFINITY, "x", "y").is_err());
        assert!(check(MAX_RK4_STEPS, f64::NAN, "x", "y").is_err());
    }
}
