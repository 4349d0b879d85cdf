//! Limits on one run, checked before the first step: a speed no railway reaches, a time step
//! so long that the axles jump over the loaded length, or so many steps that the run could not
//! finish or its history would not fit in memory are refused with the estimate in the message.
//!
//! The size and speed limits are lifted by setting the environment variable
//! `TBI_ALLOW_LARGE_RUNS=1`; the sampling check is never lifted (its result would be wrong).

use crate::error::{Error, Result};

/// Highest train speed accepted, in m/s (1080 km/h, beyond any railway vehicle).
pub const MAX_SPEED: f64 = 300.0;

/// Most time steps of one run: 5·10⁷ steps are 14 h of a 1 ms passage.
pub const MAX_STEPS: f64 = 5e7;

/// Most memory for the stored history of one run, in bytes (8 GiB).
pub const MAX_HISTORY_BYTES: f64 = 8.0 * 1024.0 * 1024.0 * 1024.0;

/// Throughput of the run-time estimate, in mode-steps per second: the streaming moving-load
/// kernel was seen to take about a minute for 10⁹ steps of a three-mode bridge.
const MODE_STEPS_PER_SECOND: f64 = 5e7;

/// The environment variable that lifts the size and speed limits.
pub const ALLOW_LARGE_RUNS: &str = "TBI_ALLOW_LARGE_RUNS";

fn large_runs_allowed() -> bool {
    std::env::var(ALLOW_LARGE_RUNS).is_ok_and(|v| v == "1")
}

/// What a run will do, as far as its limits are concerned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunExtent {
    /// Train speed, in m/s.
    pub speed: f64,
    /// Time step (s).
    pub dt: f64,
    /// Free vibration after the train has left (s).
    pub tail_s: f64,
    /// Length of the track the axles load, in m.
    pub loaded_length: f64,
    /// Bridge modes integrated.
    pub n_modes: usize,
    /// Values stored per step for the history (0 for a streaming run).
    pub stored_per_step: usize,
}

/// Refuses a run whose time step skips the loaded length, whose speed is absurd, or whose
/// step count or history memory is beyond the limits. The step count is a lower bound (the
/// train's own length is left out), so no acceptable run is refused by it.
///
/// # Errors
/// [`Error::InvalidParameter`] naming `speed` or `dt` with the estimate.
pub fn check_run(run: &RunExtent) -> Result<()> {
    let advance = run.speed * run.dt;
    if advance >= run.loaded_length {
        return Err(Error::invalid(
            "dt",
            run.dt,
            format!(
                "at {:.6} m/s ({:.6e} km/h) the axles move {advance:.6} m per step, more than \
                 the loaded length of {:.3} m: they would cross the bridge between two steps \
                 and load nothing; use dt < {:.3e} s",
                run.speed,
                run.speed * 3.6,
                run.loaded_length,
                run.loaded_length / run.speed
            ),
        ));
    }
    if large_runs_allowed() {
        return Ok(());
    }
    if run.speed > MAX_SPEED {
        return Err(Error::invalid(
            "speed",
            run.speed,
            format!(
                "{:.6e} km/h is above the limit of {:.0} km/h (set {ALLOW_LARGE_RUNS}=1 to \
                 run it anyway)",
                run.speed * 3.6,
                MAX_SPEED * 3.6
            ),
        ));
    }
    let steps = (run.loaded_length / run.speed + run.tail_s) / run.dt;
    let bytes = steps * run.stored_per_step as f64 * 8.0;
    let seconds = steps * run.n_modes.max(1) as f64 / MODE_STEPS_PER_SECOND;
    if steps > MAX_STEPS || bytes > MAX_HISTORY_BYTES {
        return Err(Error::invalid(
            "dt",
            run.dt,
            format!(
                "the run needs at least {steps:.3e} steps (limit {MAX_STEPS:.0e}), a history of \
                 {:.3} GiB (limit {:.0} GiB) and about {} at {MODE_STEPS_PER_SECOND:.0e} \
                 mode-steps/s; use a longer time step or a shorter tail, or set \
                 {ALLOW_LARGE_RUNS}=1 to run it anyway",
                bytes / 1024f64.powi(3),
                MAX_HISTORY_BYTES / 1024f64.powi(3),
                duration(seconds)
            ),
        ));
    }
    Ok(())
}

fn duration(seconds: f64) -> String {
    if seconds < 120.0 {
        format!("{seconds:.0} s")
    } else if seconds < 7200.0 {
        format!("{:.0} min", seconds / 60.0)
    } else {
        format!("{:.1} h", seconds / 3600.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(speed_kmh: f64, dt: f64) -> RunExtent {
        RunExtent {
            speed: speed_kmh / 3.6,
            dt,
            tail_s: 0.5,
            loaded_length: 10.0,
            n_modes: 3,
            stored_per_step: 4 * 3 + 3,
        }
    }

    fn message(r: RunExtent) -> String {
        check_run(&r).unwrap_err().to_string()
    }

    #[test]
    fn ordinary_runs_pass() {
        assert!(check_run(&run(200.0, 1e-3)).is_ok());
        assert!(check_run(&run(420.0, 1e-4)).is_ok());
        assert!(check_run(&run(20.0, 1e-5)).is_ok());
    }

    #[test]
    fn a_step_that_skips_the_bridge_is_refused() {
        // 1000 km/h × 0.05 s = 13.9 m > 10 m.
        let e = message(run(1000.0, 0.05));
        assert!(e.contains("'dt'") && e.contains("between two steps"), "{e}");
    }

    #[test]
    fn an_absurd_speed_is_refused() {
        let e = message(run(1e9, 1e-9));
        assert!(e.contains("'speed'") && e.contains("1080 km/h"), "{e}");
    }

    #[test]
    fn too_many_steps_are_refused_with_the_estimate() {
        // (10 m / 55.6 m/s + 0.5 s) / 1e-9 s = 6.8e8 steps.
        let e = message(run(200.0, 1e-9));
        assert!(
            e.contains("'dt'") && e.contains("6.800e8 steps") && e.contains("GiB"),
            "{e}"
        );
    }

    #[test]
    fn a_history_beyond_memory_is_refused() {
        // 6.8e6 steps (under the step limit) × 20 000 values × 8 bytes ≈ 1 TB.
        let mut r = run(200.0, 1e-7);
        r.stored_per_step = 20_000;
        let e = message(r);
        assert!(e.contains("history") && e.contains("GiB"), "{e}");
        r.stored_per_step = 0;
        assert!(check_run(&r).is_ok());
    }
}
