//! Property test: long random call sequences, legal and illegal, with valid and absurd arguments,
//! on every controller. The FMU must never crash, never return a status outside fmi2OK..fmi2Fatal,
//! never return fmi2Fatal (that would mean a contained panic: a bug), and must never hand out a
//! non-finite output.

use crate::common;

use std::ffi::{CString, c_char};

use common::{Fmu, Rng};
use controller_fmu::capi::*;
use controller_fmu::fmi2::*;
use controller_fmu::registry::CONTROLLERS;

const CALLS: usize = 120_000;

fn value(rng: &mut Rng) -> f64 {
    match rng.below(10) {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => -1e300,
        3 => 0.0,
        4 => rng.below(5) as f64,
        _ => rng.normal() * 10f64.powi(rng.below(7) as i32 - 3),
    }
}

#[test]
fn random_call_sequences_never_crash() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut calls = 0;
    let cats = [
        CString::new("logEvents").unwrap(),
        CString::new("bogus").unwrap(),
    ];
    while calls < CALLS {
        let info = CONTROLLERS[rng.below(CONTROLLERS.len() as u64) as usize];
        let f = Fmu::new(&info.model_identifier);
        let n = info.variables.len() as u64;
        let mut t = 0.0;
        let mut states: Vec<fmi2FMUstate> = Vec::new();
        let mut blob: Vec<c_char> = Vec::new();
        for _ in 0..rng.below(400) + 1 {
            calls += 1;
            let vr = if rng.below(20) == 0 {
                rng.below(1000) as u32
            } else {
                rng.below(n) as u32
            };
            let status = unsafe {
                match rng.below(22) {
                    0 => f.setup(
                        value(&mut rng).abs().min(1.0) * rng.below(2) as f64,
                        (rng.below(2) == 0).then_some(rng.below(5) as f64),
                    ),
                    1 => fmi2EnterInitializationMode(f.c),
                    2 => fmi2ExitInitializationMode(f.c),
                    3..=5 => {
                        let h = if rng.below(10) == 0 {
                            value(&mut rng)
                        } else {
                            info.default_step * (1 + rng.below(3)) as f64
                        };
                        let tt = if rng.below(10) == 0 {
                            value(&mut rng)
                        } else {
                            t
                        };
                        let s = f.step(tt, h);
                        if s == FMI2_OK {
                            t = tt + h;
                        }
                        s
                    }
                    6..=8 => {
                        let x = value(&mut rng);
                        fmi2SetReal(f.c, &vr, 1, &x)
                    }
                    9 | 10 => {
                        let mut x = 0.0;
                        let s = fmi2GetReal(f.c, &vr, 1, &mut x);
                        if s == FMI2_OK {
                            let v = &info.variables[vr as usize];
                            if v.causality == controller_fmu::variables::Causality::Output {
                                assert!(
                                    x.is_finite(),
                                    "{}: output {} = {x}",
                                    info.model_identifier,
                                    v.name
                                );
                            }
                        }
                        s
                    }
                    11 => {
                        let x = rng.below(7) as i32 - 3;
                        fmi2SetInteger(f.c, &vr, 1, &x)
                    }
                    12 => {
                        let mut x = 0;
                        fmi2GetBoolean(f.c, &vr, 1, &mut x)
                    }
                    13 => {
                        let x = rng.below(3) as i32;
                        fmi2SetBoolean(f.c, &vr, 1, &x)
                    }
                    14 => {
                        let mut s: fmi2FMUstate = std::ptr::null_mut();
                        let st = fmi2GetFMUstate(f.c, &mut s);
                        if st == FMI2_OK {
                            states.push(s);
                        }
                        st
                    }
                    15 => match states.get(rng.below(states.len() as u64 + 1) as usize) {
                        Some(&s) => {
                            let st = fmi2SetFMUstate(f.c, s);
                            let mut now = 0.0;
                            if fmi2GetRealStatus(f.c, FMI2_LAST_SUCCESSFUL_TIME, &mut now)
                                == FMI2_OK
                            {
                                t = now;
                            }
                            st
                        }
                        None => fmi2SetFMUstate(f.c, std::ptr::null_mut()),
                    },
                    16 => match states.last() {
                        Some(&s) => {
                            let mut size = 0;
                            let st = fmi2SerializedFMUstateSize(f.c, s, &mut size);
                            if st == FMI2_OK {
                                blob = vec![0; size];
                                fmi2SerializeFMUstate(f.c, s, blob.as_mut_ptr(), size)
                            } else {
                                st
                            }
                        }
                        None => FMI2_OK,
                    },
                    17 => {
                        let mut data = blob.clone();
                        if !data.is_empty() && rng.below(2) == 0 {
                            let i = rng.below(data.len() as u64) as usize;
                            data[i] ^= 1 << rng.below(8);
                        }
                        if rng.below(3) == 0 {
                            data.truncate(rng.below(data.len() as u64 + 1) as usize);
                        }
                        let mut s: fmi2FMUstate = std::ptr::null_mut();
                        let st = fmi2DeSerializeFMUstate(f.c, data.as_ptr(), data.len(), &mut s);
                        if st == FMI2_OK {
                            states.push(s);
                        }
                        st
                    }
                    18 => {
                        t = 0.0;
                        fmi2Reset(f.c)
                    }
                    19 => fmi2Terminate(f.c),
                    20 => {
                        let p = [cats[rng.below(2) as usize].as_ptr()];
                        fmi2SetDebugLogging(
                            f.c,
                            rng.below(2) as i32,
                            rng.below(2) as usize,
                            p.as_ptr(),
                        )
                    }
                    _ => {
                        let mut s = 0;
                        fmi2GetStatus(f.c, FMI2_DO_STEP_STATUS, &mut s)
                    }
                }
            };
            assert!(
                (FMI2_OK..=FMI2_ERROR).contains(&status),
                "{}: status {status}; log {:?}",
                info.model_identifier,
                f.log.take()
            );
            if rng.below(50) == 0 {
                f.log.take();
            }
        }
        for mut s in states {
            unsafe { fmi2FreeFMUstate(f.c, &mut s) };
        }
    }
    assert!(calls >= 100_000);
}
