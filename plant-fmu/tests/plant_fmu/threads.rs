//! Instances are independent: 16 live instances (several of each plant) stepped on 8 threads
//! give exactly the results of serial runs.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use std::sync::Barrier;

use common::*;

const INSTANCES: usize = 16;
const THREADS: usize = 8;
const STEPS: usize = 100;

/// Instance i: plant `IDS[(i / 2) % 4]` with input seed `i / 8`: four instances of each plant,
/// in pairs (2k, 2k + 1) of the same plant and seed, which run on different threads and must
/// agree with each other too.
fn job(i: usize) -> (&'static str, u64) {
    (IDS[(i / 2) % IDS.len()], (i / 8) as u64)
}

fn serial(i: usize) -> Vec<f64> {
    let (id, seed) = job(i);
    let fmu = Fmu::new(id);
    fmu.init();
    trajectory(
        &fmu,
        &mut Inputs::new(id, seed),
        STEPS,
        info(id).default_step,
    )
}

#[test]
fn parallel_instances_match_serial_runs() {
    let expected: Vec<Vec<f64>> = (0..INSTANCES).map(serial).collect();
    let barrier = Barrier::new(THREADS);
    let results: Vec<(usize, Vec<f64>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..THREADS)
            .map(|thread| {
                let barrier = &barrier;
                scope.spawn(move || {
                    // Each thread instantiates its instances (concurrently with the others),
                    // waits until all 16 exist, then steps its instances in turn.
                    let mine: Vec<usize> = (thread..INSTANCES).step_by(THREADS).collect();
                    let fmus: Vec<(usize, Fmu, Inputs, Vec<f64>)> = mine
                        .iter()
                        .map(|&i| {
                            let (id, seed) = job(i);
                            let fmu = Fmu::new(id);
                            fmu.init();
                            (i, fmu, Inputs::new(id, seed), Vec::new())
                        })
                        .collect();
                    barrier.wait();
                    let mut fmus = fmus;
                    for _ in 0..STEPS {
                        for (_, fmu, inputs, out) in &mut fmus {
                            out.extend(trajectory(fmu, inputs, 1, fmu.info.default_step));
                        }
                    }
                    fmus.into_iter()
                        .map(|(i, _, _, out)| (i, out))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    assert_eq!(results.len(), INSTANCES);
    for (i, out) in results {
        let (id, seed) = job(i);
        assert_bits(
            &out,
            &expected[i],
            &format!("instance {i} ({id}, seed {seed})"),
        );
    }
    // Instances with the same plant and seed agree with each other as well.
    for i in (0..INSTANCES).step_by(2) {
        assert_eq!(job(i), job(i + 1));
        assert_bits(&expected[i], &expected[i + 1], "same plant and seed");
    }
}
