//! Bad input to the VBI engine gives errors that say what is wrong, never a panic.

mod common;

use common::vbi::{SprungMass, SsBeam};
use tbi_core::coupling::{simulate_vbi, VbiOptions, VbiTrain};
use tbi_core::irregularity::{
    spectral_profile, IrregularityProfile, SpectralProfileOptions, TrackSpectra,
};
use tbi_core::passage::Track;
use tbi_core::vehicle::VehicleError;

fn sprung() -> SprungMass {
    SprungMass {
        body_mass: 20e3,
        wheel_mass: 2e3,
        wheel_roll_inertia: 1e3,
        stiffness: 1.6e6,
        damping: 2e4,
    }
}

fn message(opts: &VbiOptions, speed: f64, profile: &IrregularityProfile) -> String {
    let beam = SsBeam::span25(5.0, 2);
    let bridge = beam.bridge(0.5);
    let outputs = beam.outputs(&bridge, &[12.5]);
    simulate_vbi(
        &bridge,
        &sprung().train(),
        Track::new(0, 0),
        speed,
        &outputs,
        profile,
        opts,
    )
    .unwrap_err()
    .to_string()
}

#[test]
fn bad_run_parameters_are_named() {
    let zero = IrregularityProfile::zero();
    let ok = VbiOptions::default();
    assert!(message(&ok, -1.0, &zero).contains("speed"));
    assert!(message(&ok.clone().with_dt(0.0), 10.0, &zero).contains("dt"));
    assert!(message(&ok.clone().with_half_gauge(f64::NAN), 10.0, &zero).contains("half_gauge"));
    assert!(message(&ok.clone().with_gamma(0.4), 10.0, &zero).contains("gamma, beta"));
    // Fox-Goodwin beyond its stability limit (modes at 5 and 20 Hz: the limit is ~17 ms).
    let e = message(&ok.clone().with_dt(0.05).with_beta(1.0 / 12.0), 10.0, &zero);
    assert!(
        e.contains("conditionally stable") && e.contains("or beta = 1/4"),
        "{e}"
    );
    assert!(
        message(&ok.clone().with_x_start(Some(f64::INFINITY)), 10.0, &zero).contains("x_start")
    );
    // A profile that ends before the train leaves the bridge: refused before the run starts.
    let short = spectral_profile(
        &TrackSpectra::claus_schiehlen(),
        &SpectralProfileOptions::new(-5.0, 10.0, 1),
    )
    .unwrap();
    let m = message(&ok, 10.0, &short);
    assert!(
        m.contains("irregularity profile") && m.contains("must cover"),
        "{m}"
    );
}

#[test]
fn an_inconsistent_custom_train_is_rejected_with_the_reason() {
    let good = sprung().train();
    let mut m = good.matrices().clone();
    m.stiffness_v[(0, 0)] = f64::NAN;
    let err = VbiTrain::new("bad", m, good.dof_map().clone()).unwrap_err();
    assert!(
        matches!(err, VehicleError::InvalidModel { .. }) && err.to_string().contains("K_v"),
        "{err}"
    );
    let mut m = good.matrices().clone();
    m.mass_w[(1, 1)] = 0.0;
    let err = VbiTrain::new("bad", m, good.dof_map().clone()).unwrap_err();
    assert_eq!(err, VehicleError::NotPositiveDefinite { matrix: "M_w" });
    let mut map = good.dof_map().clone();
    map.wheelsets[0].roll_dof = 0;
    let err = VbiTrain::new("bad", good.matrices().clone(), map).unwrap_err();
    assert!(err.to_string().contains("used twice"), "{err}");
}
