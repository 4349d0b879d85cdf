//! Reading multibody (VBI) train data files into [`TrainParams`].
//!
//! The layout is that of the shipped files `python/tbi/trains/data/vbi/*.toml` (SI units
//! named in every key; sources, corrections and assumptions documented in each file and in
//! docs/vbi-matrices.md §5). Three shapes, told apart by the top-level `kind` and tables:
//!
//! * `kind = "articulated"` with `[common]` and `[[train]]` rows: the HSLM-A family
//!   (seed 002 Table 4), one [`TrainParams`] per row, laid out by [`HslmAGeometry`];
//! * `kind = "articulated"` or `"regular"` with `[geometry]`, `[power_car]`, `[side_car]`,
//!   `[central_car]` and optionally `[table3]`: a hinged train (RENFE S100, S102);
//! * `kind = "conventional"` with `[geometry]` and `[car]`: independent bogie cars (metro).
//!
//! Unknown top-level keys and tables (`source`, `[[correction]]`, `[[assumption]]`) are
//! ignored; unknown keys inside the vehicle and geometry tables are errors (a misspelt key
//! must not silently fall back to nothing). The shipped files are embedded in the library
//! ([`catalogue`]), so Rust users need no file system access to run them.

use serde::Deserialize;

use super::error::VehicleError;
use super::hslm_a::HslmAGeometry;
use super::params::{
    BodyInertia, BogieVehicleParams, ConventionalTrainParams, HingedSectionParams,
    HingedTrainParams, PassengerCarParams, SpringDashpot, Suspension, TrainEnds, TrainParams,
    WheelsetInertia,
};

/// The shipped data files: (file name, text).
pub const SHIPPED_FILES: [(&str, &str); 4] = [
    (
        "hslm_a.toml",
        include_str!("../../../../python/tbi/trains/data/vbi/hslm_a.toml"),
    ),
    (
        "renfe_s100.toml",
        include_str!("../../../../python/tbi/trains/data/vbi/renfe_s100.toml"),
    ),
    (
        "renfe_s102.toml",
        include_str!("../../../../python/tbi/trains/data/vbi/renfe_s102.toml"),
    ),
    (
        "metro_type_a.toml",
        include_str!("../../../../python/tbi/trains/data/vbi/metro_type_a.toml"),
    ),
];

/// One HSLM-A row of `hslm_a.toml` with the table values the model was built from.
#[derive(Debug, Clone, PartialEq)]
pub struct HslmARecord {
    /// The train (articulated).
    pub params: TrainParams,
    /// N, D, d of seed 002 Table 3 / EN 1991-2 Table 6.3.
    pub geometry: HslmAGeometry,
    /// Table 3 axle load P_a (N).
    pub axle_load: f64,
    /// Table 4 M_adic (N·m).
    pub additional_moment: f64,
    /// Side car body mass (kg).
    pub side_mass: f64,
    /// Central car body mass (kg).
    pub central_mass: f64,
}

/// Axle loads and distances as printed in seed 002 Table 3.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table3 {
    /// Axle loads (kN), front to rear.
    pub axle_loads_kn: Vec<f64>,
    /// Axle distances from the train nose (m).
    pub axle_distances_m: Vec<f64>,
}

/// A hinged train file (RENFE S100, S102) with its Table 3 axle list, if given.
#[derive(Debug, Clone, PartialEq)]
pub struct HingedRecord {
    /// The train (articulated or regular).
    pub params: TrainParams,
    /// Table 3 values, if the file has a `[table3]`.
    pub table3: Option<Table3>,
}

fn error(file: &str, text: &str, e: &toml::de::Error) -> VehicleError {
    let line = e
        .span()
        .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
    VehicleError::DataFile {
        file: file.to_string(),
        line,
        reason: e.message().to_string(),
    }
}

fn invalid(file: &str, reason: impl Into<String>) -> VehicleError {
    VehicleError::DataFile {
        file: file.to_string(),
        line: None,
        reason: reason.into(),
    }
}

/// Largest number of cars a train file may declare: a multibody train of 17 DOFs a car is
/// already far beyond any real train at a few hundred cars; a bigger count is a typo.
pub const MAX_CARS: usize = 1000;

/// 1-based line of the first `key = value` assignment in `text` whose value is `value`.
fn line_of(text: &str, key: &str, value: usize) -> Option<usize> {
    text.lines()
        .position(|l| {
            let l = l.split('#').next().unwrap_or("");
            match l.split_once('=') {
                Some((k, v)) => k.trim() == key && v.trim().parse::<usize>().ok() == Some(value),
                None => false,
            }
        })
        .map(|i| i + 1)
}

/// Refuses a car count above [`MAX_CARS`] before any car is built.
fn check_car_count(file: &str, text: &str, key: &str, count: usize) -> Result<(), VehicleError> {
    if count > MAX_CARS {
        return Err(VehicleError::DataFile {
            file: file.to_string(),
            line: line_of(text, key.rsplit('.').next().unwrap_or(key), count),
            reason: format!("{key} = {count}: at most {MAX_CARS} cars are supported"),
        });
    }
    Ok(())
}

fn parse<T: for<'de> Deserialize<'de>>(file: &str, text: &str) -> Result<T, VehicleError> {
    toml::from_str(text).map_err(|e| error(file, text, &e))
}

/// Validates the train and prefixes a parameter error with the file name.
fn checked(file: &str, params: TrainParams) -> Result<TrainParams, VehicleError> {
    params
        .validate()
        .map_err(|e| invalid(file, e.to_string()))?;
    Ok(params)
}

// ---------------------------------------------------------------- HSLM-A (hslm_a.toml)

#[derive(Deserialize)]
struct HslmFile {
    common: HslmCommon,
    train: Vec<HslmRow>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HslmCommon {
    primary_half_spacing_m: f64,
    secondary_half_spacing_m: f64,
    gravity_m_per_s2: f64,
    car_body_roll_inertia_kg_m2: f64,
    bogie_mass_kg: f64,
    bogie_roll_inertia_kg_m2: f64,
    wheelset_mass_kg: f64,
    wheelset_roll_inertia_kg_m2: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HslmVehicle {
    body_mass_kg: f64,
    body_pitch_inertia_kg_m2: f64,
    bogie_pitch_inertia_kg_m2: f64,
    #[serde(default)]
    additional_moment_n_m: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Unit {
    stiffness_n_per_m: f64,
    damping_n_s_per_m: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HslmRow {
    name: String,
    n_intermediate_coaches: usize,
    coach_length_m: f64,
    bogie_axle_spacing_m: f64,
    axle_load_kn: f64,
    central_car: HslmVehicle,
    side_car: HslmVehicle,
    power_car: HslmVehicle,
    primary: Unit,
    secondary: Unit,
}

/// The HSLM-A family file: one record per `[[train]]` row, in file order.
///
/// # Errors
/// [`VehicleError::DataFile`] naming `file` (and the line, for TOML errors) for bad TOML, a
/// missing or misspelt key, or a value the train model rejects.
pub fn parse_hslm_a(file: &str, text: &str) -> Result<Vec<HslmARecord>, VehicleError> {
    let doc: HslmFile = parse(file, text)?;
    let c = &doc.common;
    doc.train
        .iter()
        .map(|row| {
            check_car_count(
                file,
                text,
                "train.n_intermediate_coaches",
                row.n_intermediate_coaches,
            )?;
            let geometry = HslmAGeometry {
                n_intermediate_coaches: row.n_intermediate_coaches,
                coach_length: row.coach_length_m,
                bogie_axle_spacing: row.bogie_axle_spacing_m,
            };
            let suspension = Suspension {
                primary: SpringDashpot {
                    stiffness: row.primary.stiffness_n_per_m,
                    damping: row.primary.damping_n_s_per_m,
                },
                secondary: SpringDashpot {
                    stiffness: row.secondary.stiffness_n_per_m,
                    damping: row.secondary.damping_n_s_per_m,
                },
                primary_half_spacing: c.primary_half_spacing_m,
                secondary_half_spacing: c.secondary_half_spacing_m,
            };
            let wheelset = WheelsetInertia {
                mass: c.wheelset_mass_kg,
                roll_inertia: c.wheelset_roll_inertia_kg_m2,
            };
            let body = |v: &HslmVehicle| BodyInertia {
                mass: v.body_mass_kg,
                roll_inertia: c.car_body_roll_inertia_kg_m2,
                pitch_inertia: v.body_pitch_inertia_kg_m2,
            };
            let bogie = |v: &HslmVehicle| BodyInertia {
                mass: c.bogie_mass_kg,
                roll_inertia: c.bogie_roll_inertia_kg_m2,
                pitch_inertia: v.bogie_pitch_inertia_kg_m2,
            };
            let passenger = |v: &HslmVehicle| PassengerCarParams {
                body: body(v),
                bogie: bogie(v),
                wheelset,
                suspension,
                wheelbase_half: geometry.coach_wheelbase_half(),
            };
            let n = geometry.n_passenger_cars();
            let mut cars = vec![passenger(&row.side_car)];
            cars.extend((0..n - 2).map(|_| passenger(&row.central_car)));
            cars.push(passenger(&row.side_car));
            let params = TrainParams::Articulated(HingedTrainParams {
                name: row.name.clone(),
                power_car: BogieVehicleParams {
                    body: body(&row.power_car),
                    bogie: bogie(&row.power_car),
                    wheelset,
                    suspension,
                    bogie_pivot_half_distance: HslmAGeometry::power_car_pivot_half_distance(),
                    wheelbase_half: HslmAGeometry::power_car_wheelbase_half(),
                },
                section: HingedSectionParams {
                    cars,
                    side_half_distance: geometry.side_half_distance(),
                    central_half_distance: geometry.central_half_distance(),
                    side_car_additional_moment: row.side_car.additional_moment_n_m,
                },
                ends: HslmAGeometry::ends(),
                gravity: c.gravity_m_per_s2,
            });
            Ok(HslmARecord {
                params: checked(file, params)?,
                geometry,
                axle_load: row.axle_load_kn * 1e3,
                additional_moment: row.side_car.additional_moment_n_m,
                side_mass: row.side_car.body_mass_kg,
                central_mass: row.central_car.body_mass_kg,
            })
        })
        .collect()
}

// --------------------------------------------- explicit vehicles (RENFE files, metro file)

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct VehicleRecord {
    body_mass_kg: f64,
    body_roll_inertia_kg_m2: f64,
    body_pitch_inertia_kg_m2: f64,
    bogie_mass_kg: f64,
    bogie_roll_inertia_kg_m2: f64,
    bogie_pitch_inertia_kg_m2: f64,
    wheelset_mass_kg: f64,
    wheelset_roll_inertia_kg_m2: f64,
    primary_half_spacing_m: f64,
    secondary_half_spacing_m: f64,
    primary_stiffness_n_per_m: f64,
    primary_damping_n_s_per_m: f64,
    secondary_stiffness_n_per_m: f64,
    secondary_damping_n_s_per_m: f64,
}

impl VehicleRecord {
    fn body(&self) -> BodyInertia {
        BodyInertia {
            mass: self.body_mass_kg,
            roll_inertia: self.body_roll_inertia_kg_m2,
            pitch_inertia: self.body_pitch_inertia_kg_m2,
        }
    }
    fn bogie(&self) -> BodyInertia {
        BodyInertia {
            mass: self.bogie_mass_kg,
            roll_inertia: self.bogie_roll_inertia_kg_m2,
            pitch_inertia: self.bogie_pitch_inertia_kg_m2,
        }
    }
    fn wheelset(&self) -> WheelsetInertia {
        WheelsetInertia {
            mass: self.wheelset_mass_kg,
            roll_inertia: self.wheelset_roll_inertia_kg_m2,
        }
    }
    fn suspension(&self) -> Suspension {
        Suspension {
            primary: SpringDashpot {
                stiffness: self.primary_stiffness_n_per_m,
                damping: self.primary_damping_n_s_per_m,
            },
            secondary: SpringDashpot {
                stiffness: self.secondary_stiffness_n_per_m,
                damping: self.secondary_damping_n_s_per_m,
            },
            primary_half_spacing: self.primary_half_spacing_m,
            secondary_half_spacing: self.secondary_half_spacing_m,
        }
    }
    fn passenger(&self, wheelbase_half: f64) -> PassengerCarParams {
        PassengerCarParams {
            body: self.body(),
            bogie: self.bogie(),
            wheelset: self.wheelset(),
            suspension: self.suspension(),
            wheelbase_half,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HingedGeometry {
    front_overhang_m: f64,
    power_to_section_gap_m: f64,
    power_car_pivot_half_distance_m: f64,
    power_car_wheelbase_half_m: f64,
    side_half_distance_m: f64,
    central_half_distance_m: f64,
    passenger_wheelbase_half_m: f64,
    n_passenger_cars: usize,
    side_car_additional_moment_n_m: f64,
}

#[derive(Deserialize)]
struct HingedFile {
    kind: String,
    name: String,
    gravity_m_per_s2: f64,
    geometry: HingedGeometry,
    power_car: VehicleRecord,
    side_car: VehicleRecord,
    central_car: VehicleRecord,
    table3: Option<Table3>,
}

/// A hinged train file (`kind = "articulated"` or `"regular"`, with `[geometry]`).
///
/// # Errors
/// [`VehicleError::DataFile`] as for [`parse_hslm_a`]; also for fewer than 2 passenger cars.
pub fn parse_hinged(file: &str, text: &str) -> Result<HingedRecord, VehicleError> {
    let doc: HingedFile = parse(file, text)?;
    let g = &doc.geometry;
    let n = g.n_passenger_cars;
    check_car_count(file, text, "geometry.n_passenger_cars", n)?;
    if n < 2 {
        return Err(invalid(
            file,
            format!("geometry.n_passenger_cars = {n}: a hinged section needs at least 2 cars"),
        ));
    }
    let d1 = g.passenger_wheelbase_half_m;
    let mut cars = vec![doc.side_car.passenger(d1)];
    cars.extend((0..n - 2).map(|_| doc.central_car.passenger(d1)));
    cars.push(doc.side_car.passenger(d1));
    let p = &doc.power_car;
    let hinged = HingedTrainParams {
        name: doc.name.clone(),
        power_car: BogieVehicleParams {
            body: p.body(),
            bogie: p.bogie(),
            wheelset: p.wheelset(),
            suspension: p.suspension(),
            bogie_pivot_half_distance: g.power_car_pivot_half_distance_m,
            wheelbase_half: g.power_car_wheelbase_half_m,
        },
        section: HingedSectionParams {
            cars,
            side_half_distance: g.side_half_distance_m,
            central_half_distance: g.central_half_distance_m,
            side_car_additional_moment: g.side_car_additional_moment_n_m,
        },
        ends: TrainEnds {
            front_overhang: g.front_overhang_m,
            power_to_section_gap: g.power_to_section_gap_m,
        },
        gravity: doc.gravity_m_per_s2,
    };
    let params = match doc.kind.as_str() {
        "articulated" => TrainParams::Articulated(hinged),
        "regular" => TrainParams::Regular(hinged),
        other => {
            return Err(invalid(
                file,
                format!("kind = `{other}`: a hinged train is \"articulated\" or \"regular\""),
            ))
        }
    };
    Ok(HingedRecord {
        params: checked(file, params)?,
        table3: doc.table3,
    })
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ConventionalGeometry {
    n_cars: usize,
    car_length_m: f64,
    front_overhang_m: f64,
    pivot_half_distance_m: f64,
    wheelbase_half_m: f64,
}

#[derive(Deserialize)]
struct ConventionalFile {
    name: String,
    gravity_m_per_s2: f64,
    geometry: ConventionalGeometry,
    car: VehicleRecord,
}

/// A conventional train file (`kind = "conventional"`, identical cars).
///
/// # Errors
/// [`VehicleError::DataFile`] as for [`parse_hslm_a`]; also for `n_cars = 0`.
pub fn parse_conventional(file: &str, text: &str) -> Result<TrainParams, VehicleError> {
    let doc: ConventionalFile = parse(file, text)?;
    let g = &doc.geometry;
    if g.n_cars == 0 {
        return Err(invalid(file, "geometry.n_cars must be >= 1"));
    }
    check_car_count(file, text, "geometry.n_cars", g.n_cars)?;
    let car = BogieVehicleParams {
        body: doc.car.body(),
        bogie: doc.car.bogie(),
        wheelset: doc.car.wheelset(),
        suspension: doc.car.suspension(),
        bogie_pivot_half_distance: g.pivot_half_distance_m,
        wheelbase_half: g.wheelbase_half_m,
    };
    checked(
        file,
        TrainParams::Conventional(ConventionalTrainParams {
            name: doc.name,
            cars: vec![car; g.n_cars],
            car_length: g.car_length_m,
            front_overhang: g.front_overhang_m,
            gravity: doc.gravity_m_per_s2,
        }),
    )
}

#[derive(Deserialize)]
struct Shape {
    kind: Option<String>,
    common: Option<toml::Table>,
    train: Option<Vec<toml::Table>>,
}

/// Any VBI train file: every train it defines (ten for `hslm_a.toml`, one otherwise).
///
/// # Errors
/// [`VehicleError::DataFile`] naming `file`: bad TOML, a missing `kind`, an unknown kind, or
/// any error of [`parse_hslm_a`], [`parse_hinged`], [`parse_conventional`].
pub fn parse_train_file(file: &str, text: &str) -> Result<Vec<TrainParams>, VehicleError> {
    let shape: Shape = parse(file, text)?;
    match shape.kind.as_deref() {
        Some("articulated") if shape.common.is_some() || shape.train.is_some() => {
            Ok(parse_hslm_a(file, text)?
                .into_iter()
                .map(|r| r.params)
                .collect())
        }
        Some("articulated") | Some("regular") => Ok(vec![parse_hinged(file, text)?.params]),
        Some("conventional") => Ok(vec![parse_conventional(file, text)?]),
        Some(other) => Err(invalid(
            file,
            format!("kind = `{other}`: expected \"articulated\", \"regular\" or \"conventional\""),
        )),
        None => Err(invalid(
            file,
            "missing top-level `kind` (\"articulated\", \"regular\" or \"conventional\")",
        )),
    }
}

/// Every train of the shipped data files, in catalogue order: HSLM-A1 … A10, RENFE-S100,
/// RENFE-S102, the metro train.
///
/// # Errors
/// Only if a shipped file is broken (a bug, caught by the tests).
pub fn catalogue() -> Result<Vec<TrainParams>, VehicleError> {
    let mut out = Vec::new();
    for (file, text) in SHIPPED_FILES {
        out.extend(parse_train_file(file, text)?);
    }
    Ok(out)
}

/// The shipped train at `index` in catalogue order ([`catalogue`]).
///
/// # Errors
/// [`VehicleError::InvalidParameter`] for an index past the last train.
pub fn catalogue_entry(index: usize) -> Result<TrainParams, VehicleError> {
    let all = catalogue()?;
    let n = all.len();
    all.into_iter()
        .nth(index)
        .ok_or_else(|| VehicleError::InvalidParameter {
            name: format!("catalogue index (of {n} trains)"),
            value: index as f64,
            reason: "past the last train of the catalogue",
        })
}

/// The train of a train file's text: the one called `name` (case-insensitive), or the file's
/// only train when `name` is None.
///
/// # Errors
/// The file's own errors ([`parse_train_file`]), or [`VehicleError::DataFile`] naming the file
/// and its trains when none is called `name`, or when it defines several and `name` is None.
pub fn train_in_file(
    file: &str,
    text: &str,
    name: Option<&str>,
) -> Result<TrainParams, VehicleError> {
    let trains = parse_train_file(file, text)?;
    let known = || {
        trains
            .iter()
            .map(|t| t.name())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let refuse = |reason: String| VehicleError::DataFile {
        file: file.to_string(),
        line: None,
        reason,
    };
    match name {
        Some(n) => trains
            .iter()
            .find(|t| t.name().eq_ignore_ascii_case(n))
            .cloned()
            .ok_or_else(|| refuse(format!("no train named '{n}' (the file has: {})", known()))),
        None if trains.len() == 1 => Ok(trains[0].clone()),
        None => Err(refuse(format!(
            "the file defines {} trains ({}); pass name=",
            trains.len(),
            known()
        ))),
    }
}

/// The shipped train called `name` (case-insensitive, e.g. `"hslm-a7"`, `"RENFE-S102"`).
///
/// # Errors
/// [`VehicleError::InvalidComposition`] listing the known names if there is none.
pub fn catalogue_train(name: &str) -> Result<TrainParams, VehicleError> {
    let all = catalogue()?;
    let key = name.trim().to_uppercase();
    if let Some(t) = all.iter().find(|t| t.name().to_uppercase() == key) {
        return Ok(t.clone());
    }
    let known: Vec<&str> = all.iter().map(|t| t.name()).collect();
    Err(VehicleError::InvalidComposition {
        reason: format!(
            "no shipped VBI train named `{name}` (known: {})",
            known.join(", ")
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trains_are_found_by_index_and_by_name_in_a_file() {
        assert_eq!(catalogue_entry(10).unwrap().name(), "RENFE-S100");
        assert!(matches!(
            catalogue_entry(13),
            Err(VehicleError::InvalidParameter { .. })
        ));
        let (file, text) = SHIPPED_FILES[0];
        assert_eq!(
            train_in_file(file, text, Some("hslm-a4")).unwrap().name(),
            "HSLM-A4"
        );
        let several = train_in_file(file, text, None).unwrap_err().to_string();
        assert!(several.contains("pass name="), "{several}");
        let unknown = train_in_file(file, text, Some("ICE"))
            .unwrap_err()
            .to_string();
        assert!(unknown.contains("no train named 'ICE'"), "{unknown}");
    }

    #[test]
    fn the_shipped_files_give_thirteen_trains() {
        let all = catalogue().unwrap();
        let names: Vec<&str> = all.iter().map(|t| t.name()).collect();
        assert_eq!(names.len(), 13, "{names:?}");
        assert_eq!(names[0], "HSLM-A1");
        assert_eq!(names[9], "HSLM-A10");
        assert_eq!(&names[10..12], &["RENFE-S100", "RENFE-S102"]);
        assert_eq!(catalogue_train("hslm-a7").unwrap().name(), "HSLM-A7");
        assert!(catalogue_train("ICE").is_err());
    }

    #[test]
    fn a_misspelt_key_names_the_file_and_line() {
        let (_, text) = SHIPPED_FILES[3];
        let bad = text.replace("wheelset_mass_kg =", "wheelset_mas_kg =");
        let err = parse_train_file("metro.toml", &bad).unwrap_err();
        match &err {
            VehicleError::DataFile { file, line, reason } => {
                assert_eq!(file, "metro.toml");
                assert!(line.is_some(), "{err}");
                assert!(reason.contains("wheelset_mas"), "{reason}");
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn a_bad_value_is_reported_with_its_field() {
        let (_, text) = SHIPPED_FILES[1];
        let bad = text.replacen("body_mass_kg = 54988.0", "body_mass_kg = -1.0", 1);
        let err = parse_train_file("s100.toml", &bad).unwrap_err().to_string();
        assert!(
            err.contains("s100.toml") && err.contains("power_car.body.mass"),
            "{err}"
        );
    }

    #[test]
    fn a_huge_car_count_is_refused_with_its_line() {
        for (i, from, to, key) in [
            (3, "n_cars = 8 ", "n_cars = 80000000000 ", "geometry.n_cars"),
            (
                1,
                "n_passenger_cars = 8",
                "n_passenger_cars = 9223372036854775807",
                "geometry.n_passenger_cars",
            ),
            (
                0,
                "n_intermediate_coaches = 18",
                "n_intermediate_coaches = 9223372036854775807",
                "train.n_intermediate_coaches",
            ),
        ] {
            let (name, text) = SHIPPED_FILES[i];
            assert!(text.contains(from), "{name} has no `{from}`");
            let bad = text.replacen(from, to, 1);
            match parse_train_file(name, &bad).unwrap_err() {
                VehicleError::DataFile { file, line, reason } => {
                    assert_eq!(file, name);
                    let line = line.expect("a line number");
                    assert!(
                        bad.lines().nth(line - 1).unwrap().contains(to.trim()),
                        "{line}"
                    );
                    assert!(
                        reason.contains(key) && reason.contains("at most"),
                        "{reason}"
                    );
                }
                other => panic!("unexpected {other:?}"),
            }
        }
    }

    #[test]
    fn a_file_without_kind_is_rejected() {
        let err = parse_train_file("x.toml", "name = \"x\"\n").unwrap_err();
        assert!(err.to_string().contains("kind"), "{err}");
    }
}
