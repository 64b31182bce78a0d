//! Run-time behaviour through the C API: concurrency, FMU states, step-size handling, declared
//! dependencies, resource locations and packaged start values.

use crate::common;

use std::ffi::c_char;

use common::{Fmu, Rng, info, trajectory};
use controller_fmu::capi::*;
use controller_fmu::description;
use controller_fmu::fmi2::*;
use controller_fmu::registry::{self, CONTROLLERS};
use controller_fmu::resources;

#[test]
fn sixty_four_instances_on_eight_threads_match_serial_runs() {
    let ids: Vec<&str> = CONTROLLERS
        .iter()
        .map(|c| c.model_identifier.as_ref())
        .collect();
    let job = |k: usize| {
        let id = ids[k % ids.len()];
        (k, trajectory(id, 1000 + k as u64, 200, 1e-3))
    };
    let serial: Vec<(usize, Vec<f64>)> = (0..64).map(job).collect();
    let parallel: Vec<(usize, Vec<f64>)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..8)
            .map(|t| s.spawn(move || (0..8).map(|i| job(t * 8 + i)).collect::<Vec<_>>()))
            .collect();
        let mut all: Vec<(usize, Vec<f64>)> = handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect();
        all.sort_by_key(|(k, _)| *k);
        all
    });
    for ((k, a), (_, b)) in serial.iter().zip(&parallel) {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(a), bits(b), "instance {k} differs");
    }
}

fn drive(f: &Fmu, rng: &mut Rng, t: &mut f64, steps: usize, h: f64) -> Vec<u64> {
    let mut out = Vec::new();
    for _ in 0..steps {
        for name in f.inputs() {
            f.set(name, rng.normal());
        }
        assert_eq!(f.step(*t, h), FMI2_OK, "{:?}", f.log.take());
        *t += h;
        out.extend(f.outputs().iter().map(|x| x.to_bits()));
    }
    out
}

#[test]
fn fmu_state_round_trips_resume_bit_identically() {
    for info in CONTROLLERS {
        let id = info.model_identifier.as_ref();
        let f = Fmu::new(id);
        f.init();
        let (mut rng, mut t) = (Rng(7), 0.0);
        let h = info.default_step;
        drive(&f, &mut rng, &mut t, 50, h);
        // In-memory state and its serialized copy.
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(unsafe { fmi2GetFMUstate(f.c, &mut s) }, FMI2_OK);
        let mut size = 0usize;
        assert_eq!(
            unsafe { fmi2SerializedFMUstateSize(f.c, s, &mut size) },
            FMI2_OK
        );
        let mut bytes = vec![0 as c_char; size];
        assert_eq!(
            unsafe { fmi2SerializeFMUstate(f.c, s, bytes.as_mut_ptr(), size) },
            FMI2_OK
        );
        let (rng_at, t_at) = (Rng(rng.0), t);
        let reference = drive(&f, &mut rng, &mut t, 50, h);

        // Back to the saved state in the same instance.
        assert_eq!(unsafe { fmi2SetFMUstate(f.c, s) }, FMI2_OK);
        let (mut r2, mut t2) = (Rng(rng_at.0), t_at);
        assert_eq!(
            drive(&f, &mut r2, &mut t2, 50, h),
            reference,
            "{id}: SetFMUstate"
        );

        // Deserialized into a fresh instance.
        let g = Fmu::new(id);
        let mut s2: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(
            unsafe { fmi2DeSerializeFMUstate(g.c, bytes.as_ptr(), size, &mut s2) },
            FMI2_OK
        );
        assert_eq!(
            unsafe { fmi2SetFMUstate(g.c, s2) },
            FMI2_OK,
            "{:?}",
            g.log.take()
        );
        let (mut r3, mut t3) = (Rng(rng_at.0), t_at);
        assert_eq!(
            drive(&g, &mut r3, &mut t3, 50, h),
            reference,
            "{id}: DeSerializeFMUstate"
        );

        // Update-in-place and free.
        assert_eq!(unsafe { fmi2GetFMUstate(f.c, &mut s) }, FMI2_OK);
        assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut s) }, FMI2_OK);
        assert!(s.is_null());
        assert_eq!(unsafe { fmi2FreeFMUstate(g.c, &mut s2) }, FMI2_OK);
    }
}

#[test]
fn corrupt_truncated_and_foreign_states_are_rejected() {
    let f = Fmu::new("pid");
    f.init();
    let mut s: fmi2FMUstate = std::ptr::null_mut();
    unsafe { fmi2GetFMUstate(f.c, &mut s) };
    let mut size = 0;
    unsafe { fmi2SerializedFMUstateSize(f.c, s, &mut size) };
    let mut bytes = vec![0 as c_char; size];
    unsafe { fmi2SerializeFMUstate(f.c, s, bytes.as_mut_ptr(), size) };
    // Wrong buffer size.
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(f.c, s, bytes.as_mut_ptr(), size - 1) },
        FMI2_ERROR
    );
    let try_load = |data: &[c_char], id: &str| {
        let g = Fmu::new(id);
        let mut out: fmi2FMUstate = std::ptr::null_mut();
        let st = unsafe { fmi2DeSerializeFMUstate(g.c, data.as_ptr(), data.len(), &mut out) };
        (st, g.log.take())
    };
    let (st, log) = try_load(&bytes[..size / 2], "pid");
    assert_eq!(st, FMI2_ERROR);
    assert!(
        log.iter().any(|(_, _, m)| m.contains("truncated")),
        "{log:?}"
    );
    let mut bad = bytes.clone();
    bad[size / 2] ^= 0x20;
    let (st, log) = try_load(&bad, "pid");
    assert_eq!(st, FMI2_ERROR);
    assert!(
        log.iter().any(|(_, _, m)| m.contains("corrupted")),
        "{log:?}"
    );
    let (st, log) = try_load(&bytes, "pd");
    assert_eq!(st, FMI2_ERROR);
    assert!(
        log.iter().any(|(_, _, m)| m.contains("belongs to FMU")),
        "{log:?}"
    );
    let (st, _) = try_load(&[1, 2, 3], "pid");
    assert_eq!(st, FMI2_ERROR);
    // A handle from another instance is refused.
    let g = Fmu::new("pid");
    g.init();
    assert_eq!(unsafe { fmi2SetFMUstate(g.c, s) }, FMI2_ERROR);
    assert!(g.log.contains("was not created by this instance"));
}

#[test]
fn exact_discretization_adapts_to_any_step_size() {
    // Φ(h1 + h2) = Φ(h1) Φ(h2): with constant inputs, one step of 0.1 s equals steps of
    // 0.025 + 0.075 and ten of 0.01, to rounding.
    for info in CONTROLLERS.iter().filter(|c| c.variable_step) {
        let id = info.model_identifier.as_ref();
        let run = |hs: &[f64]| {
            let f = Fmu::new(id);
            f.init();
            for (k, name) in f.inputs().iter().enumerate() {
                f.set(name, 0.2 + 0.1 * k as f64);
            }
            let mut t = 0.0;
            for &h in hs {
                assert_eq!(f.step(t, h), FMI2_OK);
                t += h;
            }
            f.outputs()
        };
        let one = run(&[0.1]);
        for other in [run(&[0.025, 0.075]), run(&[0.01; 10])] {
            for (a, b) in one.iter().zip(&other) {
                assert!((a - b).abs() <= 1e-9 * a.abs().max(1.0), "{id}: {a} vs {b}");
            }
        }
    }
}

#[test]
fn fixed_step_controller_rejects_a_changed_step() {
    let f = Fmu::new("fopd");
    assert!(!info("fopd").variable_step);
    f.init();
    assert_eq!(f.step(0.0, 1e-3), FMI2_OK);
    assert_eq!(f.step(1e-3, 2e-3), FMI2_ERROR);
    assert!(f.log.contains("differs from the first step"));
}

#[test]
fn declared_feedthrough_covers_every_direct_dependence() {
    for info in CONTROLLERS {
        let f = Fmu::new(&info.model_identifier);
        f.init();
        for name in f.inputs() {
            f.set(name, 0.3);
        }
        assert_eq!(f.step(0.0, info.default_step), FMI2_OK);
        let base = f.outputs();
        for input in info
            .variables
            .iter()
            .filter(|v| v.causality == controller_fmu::variables::Causality::Input)
        {
            f.set(&input.name, 0.3 + 0.5);
            let moved = f.outputs();
            f.set(&input.name, 0.3);
            for ((k, out), (a, b)) in info.outputs().enumerate().zip(base.iter().zip(&moved)) {
                if a != b {
                    assert!(
                        info.feedthrough[k].contains(&input.vr),
                        "{}: `{}` reacts to `{}` without declaring it",
                        info.model_identifier,
                        out.name,
                        input.name
                    );
                }
            }
        }
    }
}

#[test]
fn start_values_from_the_resources_folder_and_every_uri_form() {
    let dir = tempfile::tempdir().unwrap();
    let res = dir.path().join("un packed%dir").join("resources");
    std::fs::create_dir_all(&res).unwrap();
    let overrides = vec![("Kp".to_string(), 3.5), ("limit".to_string(), 1.0)];
    std::fs::write(
        res.join(resources::START_VALUES_FILE),
        resources::render_start_values(&overrides),
    )
    .unwrap();
    let inf = info("pi");
    let starts = registry::apply_overrides(inf, &overrides).unwrap();
    let guid = description::guid_for(inf, &starts);
    let path = res
        .to_str()
        .unwrap()
        .replace('%', "%25")
        .replace(' ', "%20");
    for uri in [
        format!("file://{path}"),
        format!("file://{path}/"),
        format!("file:{path}"),
        format!("file://localhost{path}"),
    ] {
        let f = Fmu::with_guid(inf, &guid, Some(&uri), false).unwrap_or_else(|| panic!("{uri}"));
        f.init();
        assert_eq!(f.get("Kp"), 3.5, "{uri}");
        let mut b = 0;
        let vr = f.vr("limit");
        unsafe { fmi2GetBoolean(f.c, &vr, 1, &mut b) };
        assert_eq!(b, 1);
        // Reset returns to the packaged values, not the compiled defaults.
        f.set("Kp", 1.0);
        unsafe { fmi2Reset(f.c) };
        f.init();
        assert_eq!(f.get("Kp"), 3.5);
    }
    // Without the resources the packaged GUID cannot be matched.
    assert!(Fmu::with_guid(inf, &guid, None, false).is_none());
    // The default description does not accept the overridden resources either.
    assert!(
        Fmu::with_guid(
            inf,
            description::default_guid(inf),
            Some(&format!("file://{path}")),
            false
        )
        .is_none()
    );
}

#[test]
fn packaged_fmu_contains_consistent_description_and_resources() {
    let dir = tempfile::tempdir().unwrap();
    // The test profile builds the cdylib next to the test executable's profile directory.
    let lib = controller_fmu::package::locate_cdylib().unwrap();
    let path = controller_fmu::package::package_controller(
        "fopi",
        &[("Kp".into(), 2.0)],
        Some(&lib),
        dir.path(),
    )
    .unwrap();
    let file = std::fs::File::open(&path).unwrap();
    let mut zip = zip::ZipArchive::new(file).unwrap();
    let mut names: Vec<String> = (0..zip.len())
        .map(|i| zip.by_index(i).unwrap().name().to_string())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "binaries/linux64/fopi.so",
            "documentation/index.html",
            "modelDescription.xml",
            "resources/start_values.txt"
        ]
    );
    let mut md = String::new();
    std::io::Read::read_to_string(&mut zip.by_name("modelDescription.xml").unwrap(), &mut md)
        .unwrap();
    assert!(md.contains("name=\"Kp\"") && md.contains("start=\"2\""));
    let starts = registry::apply_overrides(info("fopi"), &[("Kp".into(), 2.0)]).unwrap();
    assert!(md.contains(&description::guid_for(info("fopi"), &starts)));
    assert!(
        controller_fmu::package::package_controller("nope", &[], Some(&lib), dir.path()).is_err()
    );
    assert!(
        controller_fmu::package::package_controller(
            "pi",
            &[("u".into(), 1.0)],
            Some(&lib),
            dir.path()
        )
        .is_err()
    );
}
