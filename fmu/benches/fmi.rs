//! One plant `fmi2DoStep` of 1 ms (the paper's control period: one RK4 step
//! of the full model) through the exported C functions, as an importer
//! calls them. Target: at most 10 us.

use std::ffi::CString;
use std::ptr;

use spw::export::fmu::{PACKAGE_FILE, Package, Part};
use spw::scenario::Scenario;
use spw_fmu::*;

fn main() {
    divan::main();
}

/// An instance of the paper's plant, initialised, from a resources folder
/// written the way `spw export fmu` writes it.
fn plant() -> fmi2Component {
    let scenario = Scenario::default();
    let (package, _) = Package::new(&scenario, Part::Plant).expect("package");
    let dir = std::env::temp_dir().join(format!("spw-fmu-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary folder");
    std::fs::write(
        dir.join(PACKAGE_FILE),
        package.to_toml_string().expect("toml"),
    )
    .expect("write");
    let guid = package.description(&dir).expect("description").guid;
    let uri = CString::new(format!("file://{}", dir.display())).expect("uri");
    let guid = CString::new(guid).expect("guid");
    unsafe {
        let c = fmi2Instantiate(
            c"bench".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            uri.as_ptr(),
            ptr::null(),
            fmi2False,
            fmi2False,
        );
        assert!(!c.is_null(), "fmi2Instantiate failed");
        assert_eq!(
            fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
            fmi2OK
        );
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        c
    }
}

#[divan::bench]
fn plant_do_step_1ms(bencher: divan::Bencher) {
    let c = plant();
    let mut start: fmi2FMUstate = ptr::null_mut();
    unsafe { assert_eq!(fmi2GetFMUstate(c, &mut start), fmi2OK) };
    let tau_vr = [0u32, 1, 2];
    let out_vr = [3u32, 4, 5, 6, 7, 8];
    let tau = [0.05, 0.02, -0.03];
    let mut out = [0.0; 6];
    // Each timed call steps from the same state (restored untimed), so the
    // wrist never wanders off over millions of iterations.
    bencher
        .with_inputs(|| unsafe { assert_eq!(fmi2SetFMUstate(c, start), fmi2OK) })
        .bench_local_values(|()| unsafe {
            fmi2SetReal(c, tau_vr.as_ptr(), 3, tau.as_ptr());
            let status = fmi2DoStep(c, 0.0, 1e-3, fmi2True);
            fmi2GetReal(c, out_vr.as_ptr(), 6, out.as_mut_ptr());
            divan::black_box((status, out))
        });
    unsafe {
        fmi2FreeFMUstate(c, &mut start);
        fmi2FreeInstance(c);
    }
}

/// The same step straight through the library (`Integrator::advance` over
/// `Plant::derivative`): the floor the C functions add to.
#[divan::bench]
fn library_advance_1ms(bencher: divan::Bencher) {
    let scenario = Scenario::default();
    let plant = scenario.setup().expect("setup").plant;
    let (package, _) = Package::new(&scenario, Part::Plant).expect("package");
    let mut x0 = spw::sim::State::zeros();
    for i in 0..3 {
        x0[i] = package.initial.q[i];
        x0[3 + i] = package.initial.qd[i];
    }
    let tau = nalgebra::Vector3::new(0.05, 0.02, -0.03);
    let mut integ = spw::sim::Integrator::new(scenario.sim.integrator).expect("integrator");
    bencher.bench_local(|| {
        let mut x = x0;
        let mut f = |s: f64, state: &spw::sim::State| plant.derivative(s, state, &tau);
        integ.advance(&mut f, 0.0, 1e-3, &mut x).expect("advance");
        divan::black_box(x)
    });
}
