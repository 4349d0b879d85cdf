//! Fixtures shared by the unit tests of several modules.

use crate::modal::RailLine;

/// Node positions, mass-normalised mode values and slopes `[node][mode]` of a simply supported
/// span of `length` in m and `mass_per_m` in kg/m, sampled at `n_nodes` equally spaced nodes:
/// ψ_n(x) = √(2/(m L)) sin(nπx/L).
pub(crate) fn ss_span_shapes(
    length: f64,
    mass_per_m: f64,
    n_modes: usize,
    n_nodes: usize,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let x: Vec<f64> = (0..n_nodes)
        .map(|i| length * i as f64 / (n_nodes - 1) as f64)
        .collect();
    let scale = (2.0 / (mass_per_m * length)).sqrt();
    let (mut values, mut slopes) = (Vec::new(), Vec::new());
    for &xi in &x {
        for n in 1..=n_modes {
            let k = n as f64 * std::f64::consts::PI / length;
            values.push(scale * (k * xi).sin());
            slopes.push(scale * k * (k * xi).cos());
        }
    }
    (x, values, slopes)
}

/// A rail line along the simply supported span of [`ss_span_shapes`], with its exact slopes.
pub(crate) fn ss_span_rail(
    name: &str,
    length: f64,
    mass_per_m: f64,
    n_modes: usize,
    n_nodes: usize,
) -> RailLine {
    let (x, values, slopes) = ss_span_shapes(length, mass_per_m, n_modes, n_nodes);
    RailLine::new(name, x, values, Some(slopes), n_modes).unwrap()
}

/// A rail line with smooth, non-zero shapes sin((j+1)·0.13·x + phase) + 0.2 at the nodes `x`
/// (no slopes given: the rail line estimates them), for tests of the force laws.
pub(crate) fn sine_rail(name: &str, x: Vec<f64>, n_modes: usize, phase: f64) -> RailLine {
    let values: Vec<f64> = x
        .iter()
        .flat_map(|&xi| (0..n_modes).map(move |j| ((j + 1) as f64 * 0.13 * xi + phase).sin() + 0.2))
        .collect();
    RailLine::new(name, x, values, None, n_modes).unwrap()
}

/// scipy.signal.butter(4, 30, fs=1000, output="sos"), printed with repr.
pub(crate) const BUTTER4_30HZ_1KHZ: [crate::record::lowpass::Section; 2] = [
    [
        6.23869835484794e-05,
        0.0001247739670969588,
        6.23869835484794e-05,
        1.0,
        -1.6746609472909773,
        0.7048586816622795,
    ],
    [1.0, 2.0, 1.0, 1.0, -1.8331252600998054, 0.8661804464426682],
];
