//! Running a batch of runs in parallel (rayon), delivering each record as it finishes.
//!
//! Runs are taken from a shared queue by every thread of the pool, train by train (so that a
//! kernel caches the data of only a few trains at a time), the trains with the longest runs
//! first and, within a train, the longest runs first (by [`RunKernel::cost`]): the short
//! runs left at the end keep every core busy to the end of a sweep whose runs differ in
//! length by a factor of three (low and high speeds). Each record goes to `sink` from the worker
//! thread that computed it, so the caller can store it at once; raising `cancel` makes every
//! worker stop at its next block of time steps. A panic inside a run is caught and reported as
//! [`RunFailure::Panic`]: it never unwinds out of the batch.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::error::{Error, Result};

use super::run::{RunFailure, RunKernel, RunRecord, RunSpec};

/// What the sink receives: the index of the run in the batch and its record or failure.
pub type RunOutcome = std::result::Result<RunRecord, RunFailure>;

/// Runs `runs` on `n_threads` threads (`None`: `RAYON_NUM_THREADS`, else the number of
/// cores). Returns when every run has finished or
/// `cancel` was raised; runs stopped by `cancel` are not reported.
pub fn run_batch<K: RunKernel + ?Sized>(
    kernel: &K,
    runs: &[RunSpec],
    n_threads: Option<usize>,
    cancel: &AtomicBool,
    sink: &(dyn Fn(usize, RunOutcome) + Sync),
) -> Result<()> {
    let cost: Vec<f64> = runs.iter().map(|r| kernel.cost(r)).collect();
    let n_trains = runs.iter().map(|r| r.train + 1).max().unwrap_or(0);
    let mut train_cost = vec![0.0_f64; n_trains];
    let mut remaining: Vec<AtomicUsize> = (0..n_trains).map(|_| AtomicUsize::new(0)).collect();
    for (r, c) in runs.iter().zip(&cost) {
        train_cost[r.train] = train_cost[r.train].max(*c);
        *remaining[r.train].get_mut() += 1;
    }
    let mut order: Vec<usize> = (0..runs.len()).collect();
    order.sort_by(|&a, &b| {
        let (ta, tb) = (runs[a].train, runs[b].train);
        train_cost[tb]
            .total_cmp(&train_cost[ta])
            .then(ta.cmp(&tb))
            .then(cost[b].total_cmp(&cost[a]))
            .then(a.cmp(&b))
    });
    // Work items: runs of one train in cost order, `group_size` at a time (runs of similar
    // length share a group, so its lanes end together).
    let size = kernel.group_size().max(1);
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for &i in &order {
        match groups.last_mut() {
            Some(g) if g.len() < size && runs[g[0]].train == runs[i].train => g.push(i),
            _ => groups.push(vec![i]),
        }
    }
    let next = AtomicUsize::new(0);
    let finished = |train: usize, n: usize| {
        if remaining[train].fetch_sub(n, Ordering::AcqRel) == n {
            kernel.done_with_train(train);
        }
    };
    let work = || loop {
        if cancel.load(Ordering::Relaxed) {
            return;
        }
        let k = next.fetch_add(1, Ordering::Relaxed);
        let Some(group) = groups.get(k) else { return };
        let specs: Vec<RunSpec> = group.iter().map(|&i| runs[i]).collect();
        let outcome = if size == 1 {
            catch_unwind(AssertUnwindSafe(|| {
                kernel
                    .run(&specs[0], cancel)
                    .map_or_else(|e| Some(vec![Err(e)]), |r| r.map(|rec| vec![Ok(rec)]))
            }))
        } else {
            catch_unwind(AssertUnwindSafe(|| kernel.run_group(&specs, cancel)))
        };
        finished(specs[0].train, group.len());
        match outcome {
            Ok(Some(results)) => {
                for (&i, result) in group.iter().zip(results) {
                    sink(i, result.map_err(RunFailure::Error));
                }
            }
            Ok(None) => return,
            Err(panic) => {
                let message = panic_message(panic.as_ref());
                for &i in group {
                    sink(i, Err(RunFailure::Panic(message.clone())));
                }
            }
        }
    };
    if n_threads == Some(0) {
        return Err(Error::invalid("n_threads", 0, "must be at least 1"));
    }
    // A pool of our own for every batch (not rayon's global one): a process forked after a
    // batch has run (multiprocessing "fork") would otherwise inherit a global pool without
    // its threads and wait on it forever. Starting two threads costs ~0.1 ms.
    let mut builder = rayon::ThreadPoolBuilder::new().thread_name(|i| format!("tbi-sweep-{i}"));
    if let Some(n) = n_threads {
        builder = builder.num_threads(n);
    }
    let pool = builder.build().map_err(|e| {
        Error::invalid(
            "n_threads",
            format!("{n_threads:?}"),
            format!("cannot start the thread pool: {e}"),
        )
    })?;
    pool.broadcast(|_| work());
    Ok(())
}

fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    /// A kernel whose record is a function of the run, that panics or fails on request.
    struct Toy;
    impl RunKernel for Toy {
        fn cost(&self, run: &RunSpec) -> f64 {
            run.speed
        }
        fn run(&self, run: &RunSpec, _cancel: &AtomicBool) -> Result<Option<RunRecord>> {
            if run.train == 7 {
                panic!("toy panic");
            }
            if run.train == 8 {
                return Err(Error::invalid("toy", 8, "fails"));
            }
            Ok(Some(RunRecord {
                max_acceleration: vec![run.speed * 2.0],
                max_displacement: vec![run.train as f64],
                n_steps: 1,
                t_exit: 0.0,
                vehicle: None,
            }))
        }
    }

    fn collect(
        runs: &[RunSpec],
        threads: Option<usize>,
    ) -> Vec<(usize, std::result::Result<f64, String>)> {
        let got = Mutex::new(Vec::new());
        let cancel = AtomicBool::new(false);
        run_batch(&Toy, runs, threads, &cancel, &|i, out| {
            got.lock().unwrap().push((
                i,
                out.map(|r| r.max_acceleration[0])
                    .map_err(|e| e.to_string()),
            ));
        })
        .unwrap();
        let mut v = got.into_inner().unwrap();
        v.sort_by_key(|x| x.0);
        v
    }

    /// Every run is reported exactly once, whatever the number of threads.
    #[test]
    fn every_run_once() {
        let runs: Vec<RunSpec> = (0..100)
            .map(|k| RunSpec {
                train: k % 5,
                speed: 1.0 + (k * 37 % 100) as f64,
                realisation: 0,
            })
            .collect();
        for threads in [Some(1), Some(2), Some(3), None] {
            let got = collect(&runs, threads);
            assert_eq!(got.len(), runs.len());
            for (k, (i, v)) in got.iter().enumerate() {
                assert_eq!(*i, k);
                assert_eq!(*v, Ok(runs[k].speed * 2.0));
            }
        }
    }

    /// A panic and an error in a run are reported for that run; the others complete.
    #[test]
    fn panics_and_errors_are_reported() {
        let runs = [
            RunSpec {
                train: 0,
                speed: 1.0,
                realisation: 0,
            },
            RunSpec {
                train: 7,
                speed: 2.0,
                realisation: 0,
            },
            RunSpec {
                train: 8,
                speed: 3.0,
                realisation: 0,
            },
            RunSpec {
                train: 1,
                speed: 4.0,
                realisation: 0,
            },
        ];
        let got = collect(&runs, Some(2));
        assert_eq!(got.len(), 4);
        assert!(got[1].1.as_ref().unwrap_err().contains("toy panic"));
        assert!(got[2].1.as_ref().unwrap_err().contains("fails"));
        assert_eq!(got[3].1, Ok(8.0));
    }

    /// A cancelled batch reports nothing it has not finished.
    #[test]
    fn cancelled_batch_stops() {
        let runs: Vec<RunSpec> = (0..10)
            .map(|k| RunSpec {
                train: 0,
                speed: k as f64 + 1.0,
                realisation: 0,
            })
            .collect();
        let cancel = AtomicBool::new(true);
        let n = AtomicUsize::new(0);
        run_batch(&Toy, &runs, Some(2), &cancel, &|_, _| {
            n.fetch_add(1, Ordering::Relaxed);
        })
        .unwrap();
        assert_eq!(n.load(Ordering::Relaxed), 0);
        assert!(run_batch(&Toy, &runs, Some(0), &cancel, &|_, _| {}).is_err());
    }
}
