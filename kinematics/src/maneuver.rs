//! The maneuvering flight model of the seed (§9.2–9.3, §10.2): a maneuvering wingbeat is the
//! global wingbeat plus trend-line deviations, `a = a_glob + b·F*`, per wing, angle, stroke and
//! Legendre coefficient, followed by the periodic closure of §6.3.
//!
//! * [`Maneuver`] — the eight maneuvers with a trend table (F_z down has none: N = 10).
//! * [`TrendTable`] — the slopes `b` of one maneuver (true values, header scale applied), with
//!   the sample size, the maximum non-dimensional force or moment and the seed's factor.
//! * [`ManeuverModel`] — the global wingbeat and one trend table per maneuver.
//!   [`ManeuverModel::seed_default`] is the corrected chapter-10 model (Appendix E) with the
//!   damaged tables substituted by Appendix D; [`ManeuverModel::seed_appendix_d`] is the
//!   chapter-9 model. Every generated maneuver reports which table it used.
//! * [`ManeuverModel::generate`] — build the wingbeat for a request (one or several maneuvers,
//!   superposed linearly; θ-only / η-only / φ-only variants of §10.1), check the rig limits of
//!   §9.3 and, if they are exceeded, scale the deviation down by bisection (never clipping).
//!
//! Asymmetric maneuvers (F_y, M_x, M_z): the seed mirrored the left-hand maneuvers onto the
//! right-hand ones (sign of F*/M* flipped, wings swapped) before fitting, so its tables hold
//! only the positive direction. A request of the opposite sign is generated as the mirror
//! image: the deviation of `|F*|` with left and right wings swapped. Symmetric maneuvers have
//! one table per direction (F_x forward/back, M_y up/down, F_z up); a request of the other sign
//! is an error.
//!
//! ```
//! use kinematics::maneuver::{GenerateOptions, Maneuver, ManeuverModel, ManeuverRequest, Strength};
//! let model = ManeuverModel::seed_default();
//! let req = ManeuverRequest::single(Maneuver::FzUp, Strength::FractionOfMax(0.5));
//! let opts = GenerateOptions { close: false, ..GenerateOptions::default() };
//! let out = model.generate(&req, &opts).unwrap();
//! assert_eq!(out.applied_scale, 1.0);
//! assert_eq!(out.sources[0].appendix, kinematics::maneuver::Appendix::E);
//! ```

use std::fmt;

use thiserror::Error;

use crate::fit::{FitError, periodic_closure};
use crate::seed::{self, SeedError};
pub use crate::trend::{
    Appendix, Axis, DamagedTable, Maneuver, Provenance, Repair, TableStatus, TrendFile, TrendRange,
    TrendTable,
};
use crate::wingbeat::{Angle, PerAngle, PerWing, Stroke, StrokeCoeffs, Wing, WingCoeffs, Wingbeat};

impl Maneuver {
    /// Parse a [`Maneuver::name`]; unknown names are an error.
    pub fn from_name(name: &str) -> Result<Maneuver, ManeuverError> {
        Maneuver::parse(name).ok_or_else(|| ManeuverError::UnknownManeuver {
            name: name.to_string(),
        })
    }
}

/// Which table a maneuver of a model uses, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct ManeuverSource {
    /// The maneuver.
    pub maneuver: Maneuver,
    /// The appendix whose table is used.
    pub appendix: Appendix,
    /// The file it was loaded from.
    pub file: String,
    /// If the model's primary appendix was replaced: the reason.
    pub substituted: Option<String>,
}

impl fmt::Display for ManeuverSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: Appendix {} ({})",
            self.maneuver,
            self.appendix.letter(),
            self.file
        )?;
        if let Some(r) = &self.substituted {
            write!(f, ", substituted: {r}")?;
        }
        Ok(())
    }
}

/// Errors of the maneuvering model.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ManeuverError {
    /// The maneuver name is not one of the eight.
    #[error(
        "unknown maneuver {name:?} (expected one of fx_forward, fx_back, fy, fz_up, mx, my_up, my_down, mz)"
    )]
    UnknownManeuver {
        /// The name given.
        name: String,
    },
    /// The requested strength is NaN or infinite.
    #[error("maneuver {maneuver}: requested strength {value} is not finite")]
    NonFinite {
        /// The maneuver.
        maneuver: Maneuver,
        /// The value.
        value: f64,
    },
    /// The requested strength lies beyond [`MAX_STRENGTH_FRACTION`] × the table's maximum:
    /// the trend lines are fitted for the seed's range (up to 1.2 × max) and say nothing
    /// about a maneuver many times stronger.
    #[error(
        "maneuver {maneuver}: requested {} is beyond ±{limit_fraction} × max (|{quantity}| ≤ \
         {limit:.4e}; the trend lines hold for the seed's range, up to 1.2 × max)",
        describe_strength(*.requested, .quantity, *.value)
    )]
    StrengthOutOfRange {
        /// The maneuver.
        maneuver: Maneuver,
        /// The strength as requested.
        requested: Strength,
        /// F* or M*.
        quantity: &'static str,
        /// The requested F*/M* (dimensionless).
        value: f64,
        /// Largest |fraction| of the maximum accepted ([`MAX_STRENGTH_FRACTION`]).
        limit_fraction: f64,
        /// Largest |F*|/|M*| accepted: `limit_fraction × |range.max|`.
        limit: f64,
    },
    /// The rig limits leave nothing of the requested deviation: even the smallest scale the
    /// bisection resolves exceeds a limit, so the result would be the global wingbeat.
    #[error(
        "maneuver {}: the rig limits leave none of the requested deviation: {} wing {} \
         exceeds its limit of {:.2}° at every scale down to {scale_tolerance:e} of the request \
         (it peaks at {:.2}° at full strength)",
        .maneuvers.join("+"), .hit.wing.name(), .hit.angle.name(),
        .hit.limit_rad.to_degrees(), .hit.peak_rad.to_degrees()
    )]
    NothingLeftWithinLimits {
        /// Names of the requested maneuvers.
        maneuvers: Vec<&'static str>,
        /// The binding limit, with the peak at full strength.
        hit: LimitHit,
        /// Smallest scale resolved by the bisection.
        scale_tolerance: f64,
    },
    /// The generated wingbeat has a NaN or infinite coefficient.
    #[error(
        "maneuver {}: the generated {} wing {} {}stroke coefficient a{index} is not finite \
         ({value})",
        .maneuvers.join("+"), .wing.name(), .angle.name(), .stroke.name()
    )]
    NonFiniteWingbeat {
        /// Names of the requested maneuvers.
        maneuvers: Vec<&'static str>,
        /// The wing.
        wing: Wing,
        /// The angle.
        angle: Angle,
        /// The stroke.
        stroke: Stroke,
        /// Index of the coefficient.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A symmetric maneuver was requested in the direction of the other table.
    #[error(
        "maneuver {maneuver}: {quantity} = {value} has the wrong sign (this table covers {quantity} of sign {direction:+}); use {other}"
    )]
    WrongDirection {
        /// The maneuver.
        maneuver: Maneuver,
        /// F* or M*.
        quantity: &'static str,
        /// The requested value.
        value: f64,
        /// The sign the table covers.
        direction: f64,
        /// The maneuver covering the other sign.
        other: &'static str,
    },
    /// The request has no components.
    #[error("empty maneuver request")]
    EmptyRequest,
    /// The model has no table for the maneuver.
    #[error("the model has no trend table for maneuver {maneuver}")]
    MissingTable {
        /// The maneuver.
        maneuver: Maneuver,
    },
    /// A rig limit is not a finite angle in `(0, max]`.
    #[error(
        "rig limit {name} = {value} rad ({:.4}°) must be a finite angle in (0, {max:.4}] rad",
        .value.to_degrees()
    )]
    InvalidLimit {
        /// Which limit.
        name: &'static str,
        /// The value (rad).
        value: f64,
        /// Largest admissible value (rad): π for the stroke, π/2 for the deviation.
        max: f64,
    },
    /// Even the global wingbeat (zero deviation) exceeds the rig limits.
    #[error(
        "the global wingbeat exceeds the rig limit: {} wing {} reaches {:.2}° (limit {:.2}°)",
        .hit.wing.name(), .hit.angle.name(), .hit.peak_rad.to_degrees(), .hit.limit_rad.to_degrees()
    )]
    GlobalExceedsLimits {
        /// The violation.
        hit: LimitHit,
    },
    /// The periodic closure failed.
    #[error("periodic closure failed: {0}")]
    Closure(#[from] FitError),
    /// Loading a table failed.
    #[error(transparent)]
    Seed(#[from] SeedError),
}

/// Largest |strength| accepted by [`ManeuverModel::resolve`], as a multiple of the table's
/// maximum |F*max| or |M*max|. The seed's series run to 1.2 × max; beyond twice the maximum the
/// trend lines are extrapolated far outside the data they were fitted to.
pub const MAX_STRENGTH_FRACTION: f64 = 2.0;

/// Strength of one maneuver component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Strength {
    /// F* or M* directly (dimensionless, signed as in the stroke-plane frame).
    Value(f64),
    /// A fraction of the table's |F*max| in the maneuver's direction (1.0 = F*max; the seed's
    /// strongest wingbeat is `range.factor`). Negative fractions mirror asymmetric maneuvers.
    FractionOfMax(f64),
}

/// A number as a person would write it: plain for moderate magnitudes, `1e308` otherwise.
fn compact(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

impl fmt::Display for Strength {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Strength::Value(v) => write!(f, "{} (absolute F*/M*)", compact(*v)),
            Strength::FractionOfMax(x) => write!(f, "{} × max", compact(*x)),
        }
    }
}

/// `strength 1e308 × max (F* = -8.3270e303)` or `M* = 1e-2 (absolute)`.
fn describe_strength(s: Strength, quantity: &str, value: f64) -> String {
    match s {
        Strength::FractionOfMax(x) => {
            format!("strength {} × max ({quantity} = {value:.4e})", compact(x))
        }
        Strength::Value(v) => format!("{quantity} = {} (absolute)", compact(v)),
    }
}

/// Which angles carry the deviation (§10.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Variant {
    /// All three angles.
    #[default]
    Full,
    /// Only one angle deviates; the others stay at the global wingbeat.
    Only(Angle),
}

/// A maneuver request: one or more components superposed linearly.
#[derive(Debug, Clone, PartialEq)]
pub struct ManeuverRequest {
    /// Components (maneuver and strength); the deviations `b·F*` are summed.
    pub components: Vec<(Maneuver, Strength)>,
    /// θ-only, η-only, φ-only or full.
    pub variant: Variant,
}

impl ManeuverRequest {
    /// One maneuver, all angles.
    pub fn single(maneuver: Maneuver, strength: Strength) -> Self {
        ManeuverRequest {
            components: vec![(maneuver, strength)],
            variant: Variant::Full,
        }
    }

    /// The same request with another variant.
    pub fn with_variant(mut self, variant: Variant) -> Self {
        self.variant = variant;
        self
    }
}

/// Rig limits of §9.3 on the geometric wing angles of either wing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigLimits {
    /// Largest admissible |φ| (rad); the seed: 90°.
    pub stroke_max_rad: f64,
    /// Largest admissible |θ| (rad); the seed: 30°.
    pub deviation_max_rad: f64,
}

impl Default for RigLimits {
    fn default() -> Self {
        RigLimits {
            stroke_max_rad: 90f64.to_radians(),
            deviation_max_rad: 30f64.to_radians(),
        }
    }
}

impl RigLimits {
    /// Limits given in degrees.
    pub fn from_degrees(stroke_max_deg: f64, deviation_max_deg: f64) -> Self {
        RigLimits {
            stroke_max_rad: stroke_max_deg.to_radians(),
            deviation_max_rad: deviation_max_deg.to_radians(),
        }
    }

    /// Check both limits: finite, positive, |φ| at most π (180°) and |θ| at most π/2 (90°).
    pub fn validate(&self) -> Result<(), ManeuverError> {
        use std::f64::consts::{FRAC_PI_2, PI};
        for (name, v, max) in [
            ("stroke_max_rad", self.stroke_max_rad, PI),
            ("deviation_max_rad", self.deviation_max_rad, FRAC_PI_2),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= max) {
                return Err(ManeuverError::InvalidLimit {
                    name,
                    value: v,
                    max,
                });
            }
        }
        Ok(())
    }
}

/// Options of [`ManeuverModel::generate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GenerateOptions {
    /// Rig limits; `None` disables the check.
    pub limits: Option<RigLimits>,
    /// Apply [`periodic_closure`] (default `true`; required before driving motors).
    pub close: bool,
    /// Samples per stroke for the limit check (default 512, plus both stroke ends).
    pub samples_per_stroke: usize,
    /// Bisection tolerance on the scale factor (default 1e-6).
    pub scale_tolerance: f64,
}

impl Default for GenerateOptions {
    fn default() -> Self {
        GenerateOptions {
            limits: Some(RigLimits::default()),
            close: true,
            samples_per_stroke: 512,
            scale_tolerance: 1e-6,
        }
    }
}

/// A rig-limit violation: which wing and angle, its peak and the limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitHit {
    /// The wing.
    pub wing: Wing,
    /// The angle (stroke or deviation).
    pub angle: Angle,
    /// Peak |angle| (rad) of the unscaled request (in [`GeneratedManeuver::limited_by`]) or of
    /// the wingbeat checked (in [`ManeuverError::GlobalExceedsLimits`]).
    pub peak_rad: f64,
    /// The limit (rad).
    pub limit_rad: f64,
}

/// The result of [`ManeuverModel::generate`].
#[derive(Debug, Clone, PartialEq)]
pub struct GeneratedManeuver {
    /// The wingbeat `a_glob + s·Σ b·F*` (closed if requested).
    pub wingbeat: Wingbeat,
    /// The requested components as F*/M* values (before limit scaling).
    pub requested: Vec<(Maneuver, f64)>,
    /// The components actually applied: `applied_scale × requested`.
    pub applied: Vec<(Maneuver, f64)>,
    /// The variant.
    pub variant: Variant,
    /// Scale on the deviation (1 if the rig limits were not hit).
    pub applied_scale: f64,
    /// The limit that forced the reduction, if any: the wing and angle that bind at the
    /// applied scale, with their peak |angle| at scale 1.
    pub limited_by: Option<LimitHit>,
    /// Which table each component used.
    pub sources: Vec<ManeuverSource>,
    /// Whether the periodic closure was applied.
    pub closed: bool,
}

/// One model entry: a trend table and where it comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelEntry {
    /// The table.
    pub table: TrendTable,
    /// Its source.
    pub source: ManeuverSource,
}

/// The maneuvering flight model: global wingbeat plus one trend table per maneuver.
#[derive(Debug, Clone, PartialEq)]
pub struct ManeuverModel {
    /// The global wingbeat (Table 6.1), not closed.
    pub global: Wingbeat,
    /// Entries in [`Maneuver::ALL`] order (missing maneuvers are absent).
    pub entries: Vec<ModelEntry>,
}

/// The embedded trend-table files: (maneuver, App. D text, App. E text).
const EMBEDDED: [(Maneuver, &str, &str); 8] = [
    (
        Maneuver::FxForward,
        include_str!("../../config/seed/appendix_d/fx_forward.toml"),
        include_str!("../../config/seed/appendix_e/fx_forward.toml"),
    ),
    (
        Maneuver::FxBack,
        include_str!("../../config/seed/appendix_d/fx_back.toml"),
        include_str!("../../config/seed/appendix_e/fx_back.toml"),
    ),
    (
        Maneuver::Fy,
        include_str!("../../config/seed/appendix_d/fy.toml"),
        include_str!("../../config/seed/appendix_e/fy.toml"),
    ),
    (
        Maneuver::FzUp,
        include_str!("../../config/seed/appendix_d/fz_up.toml"),
        include_str!("../../config/seed/appendix_e/fz_up.toml"),
    ),
    (
        Maneuver::Mx,
        include_str!("../../config/seed/appendix_d/mx.toml"),
        include_str!("../../config/seed/appendix_e/mx.toml"),
    ),
    (
        Maneuver::MyUp,
        include_str!("../../config/seed/appendix_d/my_up.toml"),
        include_str!("../../config/seed/appendix_e/my_up.toml"),
    ),
    (
        Maneuver::MyDown,
        include_str!("../../config/seed/appendix_d/my_down.toml"),
        include_str!("../../config/seed/appendix_e/my_down.toml"),
    ),
    (
        Maneuver::Mz,
        include_str!("../../config/seed/appendix_d/mz.toml"),
        include_str!("../../config/seed/appendix_e/mz.toml"),
    ),
];

fn embedded_file(app: Appendix, m: Maneuver) -> String {
    format!(
        "config/seed/appendix_{}/{}.toml",
        app.letter().to_lowercase(),
        m.name()
    )
}

impl ManeuverModel {
    /// Build a model from the global wingbeat and trend files of a primary appendix, with
    /// fallback files for damaged tables. `primary` and `fallback` are `(file name, text)`
    /// pairs per maneuver.
    pub fn from_files(
        global: Wingbeat,
        primary: &[(String, &str)],
        fallback: &[(String, &str)],
    ) -> Result<Self, ManeuverError> {
        let mut entries = Vec::new();
        for (file, text) in primary {
            match seed::parse_trend_table(text, file)? {
                TrendFile::Usable(t) => {
                    let source = ManeuverSource {
                        maneuver: t.maneuver,
                        appendix: t.appendix,
                        file: file.clone(),
                        substituted: None,
                    };
                    entries.push(ModelEntry { table: t, source });
                }
                TrendFile::Damaged(d) => {
                    let mut found = None;
                    for (ffile, ftext) in fallback {
                        if let TrendFile::Usable(t) = seed::parse_trend_table(ftext, ffile)?
                            && t.maneuver == d.maneuver
                            && t.appendix == d.substitute
                        {
                            found = Some((ffile.clone(), t));
                            break;
                        }
                    }
                    let (ffile, t) = found.ok_or(ManeuverError::MissingTable {
                        maneuver: d.maneuver,
                    })?;
                    let source = ManeuverSource {
                        maneuver: t.maneuver,
                        appendix: t.appendix,
                        file: ffile,
                        substituted: Some(format!(
                            "Appendix {} table unusable ({}): {}",
                            d.appendix.letter(),
                            d.file,
                            d.defect
                        )),
                    };
                    entries.push(ModelEntry { table: t, source });
                }
            }
        }
        entries.sort_by_key(|e| e.table.maneuver);
        Ok(ManeuverModel { global, entries })
    }

    /// The corrected chapter-10 model (Appendix E, F*max and factors of §10.2), with
    /// Appendix D substituted for the tables that are unusable in Appendix E
    /// (F_x forward, M_x, M_y down, M_y up; see `docs/seed-data.md`).
    pub fn seed_default() -> Self {
        Self::embedded(Appendix::E)
    }

    /// The chapter-9 model (Appendix D, range lines of Appendix D).
    pub fn seed_appendix_d() -> Self {
        Self::embedded(Appendix::D)
    }

    fn embedded(app: Appendix) -> Self {
        let files = |a: Appendix| -> Vec<(String, &'static str)> {
            EMBEDDED
                .iter()
                .map(|(m, d, e)| (embedded_file(a, *m), if a == Appendix::D { *d } else { *e }))
                .collect()
        };
        let fallback = files(Appendix::D);
        // The embedded files are checked by unit tests; failure is a build defect.
        match Self::from_files(seed::global_wingbeat(), &files(app), &fallback) {
            Ok(m) => m,
            Err(e) => panic!("embedded seed tables are invalid: {e}"),
        }
    }

    /// The entry of `m`.
    pub fn entry(&self, m: Maneuver) -> Result<&ModelEntry, ManeuverError> {
        self.entries
            .iter()
            .find(|e| e.table.maneuver == m)
            .ok_or(ManeuverError::MissingTable { maneuver: m })
    }

    /// The table of `m`.
    pub fn table(&self, m: Maneuver) -> Result<&TrendTable, ManeuverError> {
        self.entry(m).map(|e| &e.table)
    }

    /// Which table each maneuver uses.
    pub fn sources(&self) -> Vec<ManeuverSource> {
        self.entries.iter().map(|e| e.source.clone()).collect()
    }

    /// Resolve a strength to a signed F*/M* value. NaN, infinite and strengths beyond
    /// [`MAX_STRENGTH_FRACTION`] × |max| are errors naming the maneuver and the value.
    pub fn resolve(&self, m: Maneuver, s: Strength) -> Result<f64, ManeuverError> {
        let raw = match s {
            Strength::Value(v) | Strength::FractionOfMax(v) => v,
        };
        if !raw.is_finite() {
            return Err(ManeuverError::NonFinite {
                maneuver: m,
                value: raw,
            });
        }
        let max = self.table(m)?.range.max;
        let v = match s {
            Strength::Value(v) => v,
            Strength::FractionOfMax(x) => x * max,
        };
        let limit = MAX_STRENGTH_FRACTION * max.abs();
        // The fraction is compared directly as well: `x · max` can round back into range
        // (or underflow) for absurd fractions of a tiny maximum.
        let fraction_ok = match s {
            Strength::FractionOfMax(x) => x.abs() <= MAX_STRENGTH_FRACTION,
            Strength::Value(_) => true,
        };
        if !(fraction_ok && v.is_finite() && v.abs() <= limit) {
            return Err(ManeuverError::StrengthOutOfRange {
                maneuver: m,
                requested: s,
                quantity: m.quantity(),
                value: v,
                limit_fraction: MAX_STRENGTH_FRACTION,
                limit,
            });
        }
        if m.symmetric() && v != 0.0 && v.signum() != m.direction() {
            let other = match m {
                Maneuver::FxForward => "fx_back",
                Maneuver::FxBack => "fx_forward",
                Maneuver::MyUp => "my_down",
                Maneuver::MyDown => "my_up",
                _ => "fz_down (no table in the seed: N = 10)",
            };
            return Err(ManeuverError::WrongDirection {
                maneuver: m,
                quantity: m.quantity(),
                value: v,
                direction: m.direction(),
                other,
            });
        }
        Ok(v)
    }

    /// The deviation `Σ b·F*` of a request (rad), per wing, angle and stroke, before the
    /// variant is applied. Asymmetric components of the opposite sign are mirrored.
    pub fn deviation(
        &self,
        components: &[(Maneuver, f64)],
    ) -> Result<PerWing<WingCoeffs>, ManeuverError> {
        let mut dev = zero_like(&self.global);
        for &(m, v) in components {
            let t = self.table(m)?;
            let mirrored = !m.symmetric() && v.signum() != m.direction() && v != 0.0;
            let mag = if mirrored { -v } else { v };
            for wing in Wing::BOTH {
                // Mirror: the left wing of a negative request is the right wing of the positive.
                let src = if mirrored { wing.other() } else { wing };
                for angle in Angle::ALL {
                    for stroke in [Stroke::Down, Stroke::Up] {
                        let b = t.b.get(src).get(angle).get(stroke);
                        let d = dev.get_mut(wing).get_mut(angle).get_mut(stroke);
                        for (di, bi) in d.iter_mut().zip(b) {
                            *di += bi * mag;
                        }
                    }
                }
            }
        }
        Ok(dev)
    }

    /// Generate the maneuvering wingbeat of `req` (see the module docs).
    pub fn generate(
        &self,
        req: &ManeuverRequest,
        opts: &GenerateOptions,
    ) -> Result<GeneratedManeuver, ManeuverError> {
        if req.components.is_empty() {
            return Err(ManeuverError::EmptyRequest);
        }
        let mut requested = Vec::with_capacity(req.components.len());
        let mut sources = Vec::with_capacity(req.components.len());
        for &(m, s) in &req.components {
            requested.push((m, self.resolve(m, s)?));
            sources.push(self.entry(m)?.source.clone());
        }
        let mut dev = self.deviation(&requested)?;
        if let Variant::Only(keep) = req.variant {
            for wing in Wing::BOTH {
                for angle in Angle::ALL {
                    if angle != keep {
                        let c = dev.get_mut(wing).get_mut(angle);
                        c.down.iter_mut().for_each(|x| *x = 0.0);
                        c.up.iter_mut().for_each(|x| *x = 0.0);
                    }
                }
            }
        }
        let build = |s: f64| -> Result<Wingbeat, ManeuverError> {
            let wb = add_scaled(&self.global, &dev, s);
            if opts.close {
                Ok(periodic_closure(&wb)?)
            } else {
                Ok(wb)
            }
        };
        let names = || req.components.iter().map(|(m, _)| m.name()).collect();
        let n = opts.samples_per_stroke.max(2);
        let mut scale = 1.0;
        let mut limited_by = None;
        let full = build(1.0)?;
        if let Some((wing, angle, stroke, index, value)) = first_non_finite(&full) {
            return Err(ManeuverError::NonFiniteWingbeat {
                maneuvers: names(),
                wing,
                angle,
                stroke,
                index,
                value,
            });
        }
        let wingbeat = match opts.limits {
            None => full,
            Some(lim) => {
                lim.validate()?;
                match worst_violation(&full, &lim, n) {
                    None => full,
                    Some(hit) => {
                        let base = build(0.0)?;
                        if let Some(h0) = worst_violation(&base, &lim, n) {
                            return Err(ManeuverError::GlobalExceedsLimits { hit: h0 });
                        }
                        // Bisection on the scale: lo feasible, hi infeasible.
                        let (mut lo, mut hi) = (0.0f64, 1.0f64);
                        let mut best = base;
                        let mut binding = hit;
                        let tol = if opts.scale_tolerance > 0.0 && opts.scale_tolerance < 0.5 {
                            opts.scale_tolerance
                        } else {
                            GenerateOptions::default().scale_tolerance
                        };
                        while hi - lo > tol {
                            let mid = 0.5 * (lo + hi);
                            let wb = build(mid)?;
                            match worst_violation(&wb, &lim, n) {
                                None => {
                                    lo = mid;
                                    best = wb;
                                }
                                Some(h) => {
                                    hi = mid;
                                    binding = h;
                                }
                            }
                        }
                        // Report the constraint that binds at the applied scale, with its
                        // peak at the full (unscaled) request.
                        let hit = LimitHit {
                            peak_rad: peak_abs(&full, binding.wing, binding.angle, n),
                            ..binding
                        };
                        // No feasible scale above the tolerance: what is left is the global
                        // wingbeat, not the maneuver asked for.
                        if lo <= 0.0 {
                            return Err(ManeuverError::NothingLeftWithinLimits {
                                maneuvers: names(),
                                hit,
                                scale_tolerance: tol,
                            });
                        }
                        limited_by = Some(hit);
                        scale = lo;
                        best
                    }
                }
            }
        };
        let applied = requested.iter().map(|&(m, v)| (m, v * scale)).collect();
        Ok(GeneratedManeuver {
            wingbeat,
            requested,
            applied,
            variant: req.variant,
            applied_scale: scale,
            limited_by,
            sources,
            closed: opts.close,
        })
    }

    /// The seed's series of `steps` wingbeats for one maneuver (§9.3, §10.1: the RoboFly runs
    /// use 20): strengths uniformly from 0 to `range.factor × F*max`, each generated with
    /// `opts`.
    pub fn series(
        &self,
        m: Maneuver,
        steps: usize,
        variant: Variant,
        opts: &GenerateOptions,
    ) -> Result<Vec<GeneratedManeuver>, ManeuverError> {
        let t = self.table(m)?;
        let top = t.range.factor;
        (0..steps)
            .map(|i| {
                let x = if steps > 1 {
                    top * i as f64 / (steps - 1) as f64
                } else {
                    top
                };
                self.generate(
                    &ManeuverRequest::single(m, Strength::FractionOfMax(x)).with_variant(variant),
                    opts,
                )
            })
            .collect()
    }
}

/// The first NaN or infinite coefficient of `wb`: wing, angle, stroke, index and value.
fn first_non_finite(wb: &Wingbeat) -> Option<(Wing, Angle, Stroke, usize, f64)> {
    for wing in Wing::BOTH {
        for angle in Angle::ALL {
            for stroke in [Stroke::Down, Stroke::Up] {
                let c = wb.coeffs(wing, angle).get(stroke);
                if let Some((i, &v)) = c.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                    return Some((wing, angle, stroke, i, v));
                }
            }
        }
    }
    None
}

fn zero_like(wb: &Wingbeat) -> PerWing<WingCoeffs> {
    PerWing::from_fn(|w| {
        PerAngle::from_fn(|a| {
            let c = wb.coeffs(w, a);
            StrokeCoeffs {
                down: vec![0.0; c.down.len()],
                up: vec![0.0; c.up.len()],
            }
        })
    })
}

fn add_scaled(global: &Wingbeat, dev: &PerWing<WingCoeffs>, s: f64) -> Wingbeat {
    let mut wb = global.clone();
    for wing in Wing::BOTH {
        for angle in Angle::ALL {
            for stroke in [Stroke::Down, Stroke::Up] {
                let d = dev.get(wing).get(angle).get(stroke);
                let c = wb.wings.get_mut(wing).get_mut(angle).get_mut(stroke);
                if c.len() < d.len() {
                    c.resize(d.len(), 0.0);
                }
                for (ci, di) in c.iter_mut().zip(d) {
                    *ci += s * di;
                }
            }
        }
    }
    wb
}

/// Peak |angle| of one wing and angle over both strokes (rad), sampled.
pub fn peak_abs(wb: &Wingbeat, wing: Wing, angle: Angle, samples_per_stroke: usize) -> f64 {
    let n = samples_per_stroke.max(2);
    let mut peak = 0.0f64;
    let mut v = [0.0];
    for stroke in [Stroke::Down, Stroke::Up] {
        let c = wb.coeffs(wing, angle).get(stroke);
        for i in 0..=n {
            let x = -1.0 + 2.0 * i as f64 / n as f64;
            // Values only: the limit check needs no derivatives.
            crate::legendre::series_with_derivatives(c, 0, x, &mut v);
            if v[0].is_nan() {
                return f64::NAN; // f64::max would drop it
            }
            peak = peak.max(v[0].abs());
        }
    }
    peak
}

/// The worst rig-limit violation of `wb` (largest peak/limit ratio), if any.
pub fn worst_violation(
    wb: &Wingbeat,
    lim: &RigLimits,
    samples_per_stroke: usize,
) -> Option<LimitHit> {
    let mut worst: Option<(f64, LimitHit)> = None;
    for wing in Wing::BOTH {
        for (angle, limit) in [
            (Angle::Stroke, lim.stroke_max_rad),
            (Angle::Deviation, lim.deviation_max_rad),
        ] {
            let peak = peak_abs(wb, wing, angle, samples_per_stroke);
            // NaN peaks count as violations.
            let exceeded = peak > limit || peak.is_nan();
            if exceeded {
                let ratio = if peak.is_nan() {
                    f64::INFINITY
                } else {
                    peak / limit
                };
                if worst.as_ref().is_none_or(|(r, _)| ratio > *r) {
                    worst = Some((
                        ratio,
                        LimitHit {
                            wing,
                            angle,
                            peak_rad: peak,
                            limit_rad: limit,
                        },
                    ));
                }
            }
        }
    }
    worst.map(|(_, h)| h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn raw() -> GenerateOptions {
        GenerateOptions {
            close: false,
            ..GenerateOptions::default()
        }
    }

    fn dev_of(model: &ManeuverModel, wb: &Wingbeat) -> PerWing<WingCoeffs> {
        PerWing::from_fn(|w| {
            PerAngle::from_fn(|a| {
                let c = wb.coeffs(w, a);
                let g = model.global.coeffs(w, a);
                StrokeCoeffs {
                    down: c.down.iter().zip(&g.down).map(|(x, y)| x - y).collect(),
                    up: c.up.iter().zip(&g.up).map(|(x, y)| x - y).collect(),
                }
            })
        })
    }

    #[test]
    fn default_model_sources_are_reported() {
        let m = ManeuverModel::seed_default();
        assert_eq!(m.entries.len(), 8);
        let src = |x: Maneuver| m.entry(x).unwrap().source.clone();
        for x in [Maneuver::FxBack, Maneuver::Fy, Maneuver::FzUp, Maneuver::Mz] {
            assert_eq!(src(x).appendix, Appendix::E, "{x}");
            assert!(src(x).substituted.is_none());
        }
        for x in [
            Maneuver::FxForward,
            Maneuver::Mx,
            Maneuver::MyDown,
            Maneuver::MyUp,
        ] {
            let s = src(x);
            assert_eq!(s.appendix, Appendix::D, "{x}");
            assert!(
                s.substituted.as_deref().unwrap().contains("Appendix E"),
                "{s}"
            );
        }
        let d = ManeuverModel::seed_appendix_d();
        assert!(
            d.entries
                .iter()
                .all(|e| e.source.appendix == Appendix::D && e.source.substituted.is_none())
        );
        // §10.2 maxima and factors in the default model.
        let t = m.table(Maneuver::FzUp).unwrap();
        assert_relative_eq!(t.range.max, -0.8327e-4, max_relative = 1e-12);
        assert_relative_eq!(t.range.factor, 0.9333);
        assert_eq!(t.sample_size, Some(405));
        // Header scale applied: b = printed × 10³.
        assert_relative_eq!(t.b.right.stroke.down[1], 5.1156e3, max_relative = 1e-12);
        assert_eq!(t.printed.right.stroke.down[1], 5.1156);
    }

    #[test]
    fn deviation_magnitudes_match_index_finding() {
        // Δa = b·F* is of order 0.01–0.3 rad at F*max for the largest coefficients (App. E
        // F_y η_L reaches 0.60 rad with its printed ·10⁴ header; see docs/seed-data.md).
        for model in [
            ManeuverModel::seed_default(),
            ManeuverModel::seed_appendix_d(),
        ] {
            for e in &model.entries {
                let t = &e.table;
                let mut largest = 0.0f64;
                for w in Wing::BOTH {
                    for a in Angle::ALL {
                        let c = t.b.get(w).get(a);
                        for x in c.down.iter().chain(&c.up) {
                            largest = largest.max((x * t.range.max).abs());
                        }
                    }
                }
                assert!(
                    (0.01..=0.65).contains(&largest),
                    "{} App. {}: largest |b·F*max| = {largest}",
                    t.maneuver,
                    t.appendix.letter()
                );
            }
        }
    }

    #[test]
    fn symmetric_maneuvers_identical_wings() {
        let model = ManeuverModel::seed_default();
        for m in [
            Maneuver::FxForward,
            Maneuver::FxBack,
            Maneuver::FzUp,
            Maneuver::MyUp,
            Maneuver::MyDown,
        ] {
            let g = model
                .generate(
                    &ManeuverRequest::single(m, Strength::FractionOfMax(0.7)),
                    &raw(),
                )
                .unwrap();
            assert_eq!(g.wingbeat.wings.left, g.wingbeat.wings.right, "{m}");
            assert_ne!(g.wingbeat, model.global, "{m}");
        }
    }

    #[test]
    fn asymmetric_maneuvers_mirror_and_differ() {
        let model = ManeuverModel::seed_default();
        for m in [Maneuver::Fy, Maneuver::Mx, Maneuver::Mz] {
            let pos = model
                .generate(
                    &ManeuverRequest::single(m, Strength::FractionOfMax(0.6)),
                    &raw(),
                )
                .unwrap();
            let neg = model
                .generate(
                    &ManeuverRequest::single(m, Strength::FractionOfMax(-0.6)),
                    &raw(),
                )
                .unwrap();
            assert_ne!(pos.wingbeat.wings.left, pos.wingbeat.wings.right, "{m}");
            // The negative direction is the mirror image (wings swapped).
            assert_eq!(neg.wingbeat, pos.wingbeat.swapped(), "{m}");
        }
    }

    #[test]
    fn roll_moves_supination_point_up_left_down_right() {
        // §10.2 M_x: left supination point elevated, right one lowered below the stroke plane.
        for model in [
            ManeuverModel::seed_default(),
            ManeuverModel::seed_appendix_d(),
        ] {
            let g = model
                .generate(
                    &ManeuverRequest::single(Maneuver::Mx, Strength::FractionOfMax(1.0)),
                    &raw(),
                )
                .unwrap();
            let d = dev_of(&model, &g.wingbeat);
            // Pₙ(1) = 1: the value at the end of the downstroke is the sum of the coefficients.
            let sup = |w: Wing| d.get(w).deviation.down.iter().sum::<f64>();
            assert!(
                sup(Wing::Left) > 0.0,
                "left Δθ at supination {}",
                sup(Wing::Left)
            );
            assert!(
                sup(Wing::Right) < 0.0,
                "right Δθ at supination {}",
                sup(Wing::Right)
            );
        }
    }

    #[test]
    fn fz_up_increases_stroke_amplitude() {
        // F* < 0 for F_z up: the stroke amplitude (−a₁ down, +a₁ up) grows.
        let model = ManeuverModel::seed_default();
        let g = model
            .generate(
                &ManeuverRequest::single(Maneuver::FzUp, Strength::FractionOfMax(0.5)),
                &raw(),
            )
            .unwrap();
        let phi = &g.wingbeat.wings.right.stroke;
        let gphi = &model.global.wings.right.stroke;
        assert!(-phi.down[1] > -gphi.down[1]);
        assert!(phi.up[1] > gphi.up[1]);
    }

    #[test]
    fn pitch_maneuvers_shift_mean_stroke_angle() {
        // §10.2: M_y down shifts the mean stroke angle backwards (φ > 0 is behind), M_y up
        // forwards: checks the sign convention of M*max.
        let model = ManeuverModel::seed_default();
        for (m, sign) in [(Maneuver::MyDown, 1.0), (Maneuver::MyUp, -1.0)] {
            let g = model
                .generate(
                    &ManeuverRequest::single(m, Strength::FractionOfMax(1.0)),
                    &raw(),
                )
                .unwrap();
            let d = dev_of(&model, &g.wingbeat);
            let dmean = model.global.down_up * d.right.stroke.down[0]
                + (1.0 - model.global.down_up) * d.right.stroke.up[0];
            assert!(dmean * sign > 0.0, "{m}: Δφ mean {dmean}");
        }
    }

    #[test]
    fn zero_strength_is_global() {
        let model = ManeuverModel::seed_default();
        let g = model
            .generate(
                &ManeuverRequest::single(Maneuver::Mz, Strength::Value(0.0)),
                &raw(),
            )
            .unwrap();
        assert_eq!(g.wingbeat, model.global);
        assert_eq!(g.applied_scale, 1.0);
        assert!(g.limited_by.is_none());
    }

    #[test]
    fn zero_strength_is_closed_global() {
        let model = ManeuverModel::seed_default();
        let g = model
            .generate(
                &ManeuverRequest::single(Maneuver::FxBack, Strength::Value(0.0)),
                &GenerateOptions::default(),
            )
            .unwrap();
        let closed = periodic_closure(&model.global).unwrap();
        assert_eq!(g.wingbeat, closed);
        assert!(g.closed);
        assert!(g.wingbeat.max_jump(1) < 1e-6 * 2.0 * std::f64::consts::PI * 189.0);
    }

    #[test]
    fn superposition_is_linear() {
        let model = ManeuverModel::seed_default();
        let opts = GenerateOptions {
            limits: None,
            ..raw()
        };
        let a = (Maneuver::FzUp, Strength::Value(-0.3e-4));
        let b = (Maneuver::Mz, Strength::Value(0.2e-4));
        let ga = model
            .generate(
                &ManeuverRequest {
                    components: vec![a],
                    variant: Variant::Full,
                },
                &opts,
            )
            .unwrap();
        let gb = model
            .generate(
                &ManeuverRequest {
                    components: vec![b],
                    variant: Variant::Full,
                },
                &opts,
            )
            .unwrap();
        let gab = model
            .generate(
                &ManeuverRequest {
                    components: vec![a, b],
                    variant: Variant::Full,
                },
                &opts,
            )
            .unwrap();
        let (da, db, dab) = (
            dev_of(&model, &ga.wingbeat),
            dev_of(&model, &gb.wingbeat),
            dev_of(&model, &gab.wingbeat),
        );
        for w in Wing::BOTH {
            for an in Angle::ALL {
                for s in [Stroke::Down, Stroke::Up] {
                    let (x, y, z) = (
                        da.get(w).get(an).get(s),
                        db.get(w).get(an).get(s),
                        dab.get(w).get(an).get(s),
                    );
                    for i in 0..x.len() {
                        assert_relative_eq!(z[i], x[i] + y[i], epsilon = 1e-12);
                    }
                }
            }
        }
        assert_eq!(gab.sources.len(), 2);
    }

    #[test]
    fn variants_change_only_their_angle() {
        let model = ManeuverModel::seed_default();
        for keep in Angle::ALL {
            let g = model
                .generate(
                    &ManeuverRequest::single(Maneuver::Fy, Strength::FractionOfMax(0.8))
                        .with_variant(Variant::Only(keep)),
                    &GenerateOptions {
                        limits: None,
                        ..raw()
                    },
                )
                .unwrap();
            for w in Wing::BOTH {
                for a in Angle::ALL {
                    let same = g.wingbeat.coeffs(w, a) == model.global.coeffs(w, a);
                    assert_eq!(same, a != keep, "keep {keep:?}, {w:?} {a:?}");
                }
            }
        }
    }

    #[test]
    fn limit_reduction_respects_limit_and_is_reported() {
        let model = ManeuverModel::seed_default();
        // F_z up at 1.2 F*max exceeds 90° stroke (the seed reduced it to 0.9333).
        let g = model
            .generate(
                &ManeuverRequest::single(Maneuver::FzUp, Strength::FractionOfMax(1.2)),
                &raw(),
            )
            .unwrap();
        let hit = g.limited_by.expect("limit must be reported");
        assert_eq!(hit.angle, Angle::Stroke);
        assert!(hit.peak_rad > hit.limit_rad);
        assert!(
            g.applied_scale < 1.0 && g.applied_scale > 0.5,
            "{}",
            g.applied_scale
        );
        // The seed's factor 0.9333 at the granularity of 1/15: the reduced strength lies between.
        let frac = 1.2 * g.applied_scale;
        assert!(frac > 0.9333 && frac < 1.0, "effective fraction {frac}");
        for w in Wing::BOTH {
            assert!(peak_abs(&g.wingbeat, w, Angle::Stroke, 512) <= hit.limit_rad);
        }
        // Just above the applied scale the limit is exceeded: the reduction is tight.
        let g2 = model
            .generate(
                &ManeuverRequest::single(
                    Maneuver::FzUp,
                    Strength::FractionOfMax(1.2 * (g.applied_scale + 1e-3)),
                ),
                &raw(),
            )
            .unwrap();
        assert!(g2.limited_by.is_some());
        assert_relative_eq!(g.applied[0].1, g.requested[0].1 * g.applied_scale);
        // Custom limits.
        let tight = GenerateOptions {
            limits: Some(RigLimits::from_degrees(80.0, 30.0)),
            ..raw()
        };
        let g3 = model
            .generate(
                &ManeuverRequest::single(Maneuver::FzUp, Strength::FractionOfMax(1.2)),
                &tight,
            )
            .unwrap();
        assert!(g3.applied_scale < g.applied_scale);
    }

    #[test]
    fn mz_right_wing_limit_matches_seed_factor() {
        // The App. E M_z header repair: right-wing φ hits 90° between 0.9333 and 1.0 M*max.
        let model = ManeuverModel::seed_default();
        let at = |f: f64| {
            model
                .generate(
                    &ManeuverRequest::single(Maneuver::Mz, Strength::FractionOfMax(f)),
                    &raw(),
                )
                .unwrap()
        };
        assert!(at(0.9333).limited_by.is_none());
        let h = at(1.0).limited_by.unwrap();
        assert_eq!((h.wing, h.angle), (Wing::Right, Angle::Stroke));
    }

    #[test]
    fn invalid_requests_are_errors() {
        let model = ManeuverModel::seed_default();
        let e = model
            .generate(
                &ManeuverRequest::single(Maneuver::Fy, Strength::Value(f64::NAN)),
                &raw(),
            )
            .unwrap_err();
        assert!(
            matches!(
                e,
                ManeuverError::NonFinite {
                    maneuver: Maneuver::Fy,
                    ..
                }
            ),
            "{e}"
        );
        let e = model
            .generate(
                &ManeuverRequest::single(Maneuver::FxForward, Strength::Value(-1e-5)),
                &raw(),
            )
            .unwrap_err();
        assert!(matches!(e, ManeuverError::WrongDirection { .. }), "{e}");
        assert!(e.to_string().contains("fx_back"));
        assert!(matches!(
            Maneuver::from_name("fz_down"),
            Err(ManeuverError::UnknownManeuver { .. })
        ));
        assert_eq!(Maneuver::from_name("my_up").unwrap(), Maneuver::MyUp);
        let e = model
            .generate(
                &ManeuverRequest {
                    components: vec![],
                    variant: Variant::Full,
                },
                &raw(),
            )
            .unwrap_err();
        assert_eq!(e, ManeuverError::EmptyRequest);
        let bad = GenerateOptions {
            limits: Some(RigLimits::from_degrees(f64::NAN, 30.0)),
            ..raw()
        };
        let e = model
            .generate(
                &ManeuverRequest::single(Maneuver::Fy, Strength::FractionOfMax(0.1)),
                &bad,
            )
            .unwrap_err();
        assert!(matches!(e, ManeuverError::InvalidLimit { .. }));
    }

    #[test]
    fn absurd_strengths_are_errors_naming_maneuver_and_value() {
        let model = ManeuverModel::seed_default();
        let gen_ = |m: Maneuver, s: Strength| {
            model.generate(&ManeuverRequest::single(m, s), &GenerateOptions::default())
        };
        for s in [
            Strength::FractionOfMax(1e308),
            Strength::FractionOfMax(-1e308),
            Strength::FractionOfMax(2.0001),
            Strength::Value(-1e308),
            Strength::Value(2.1 * -0.8327e-4),
        ] {
            let e = gen_(Maneuver::FzUp, s).expect_err("out of range");
            assert!(
                matches!(
                    e,
                    ManeuverError::StrengthOutOfRange {
                        maneuver: Maneuver::FzUp,
                        ..
                    }
                ),
                "{s}: {e}"
            );
            let msg = e.to_string();
            assert!(
                msg.contains("maneuver fz_up") && msg.contains("F*"),
                "{msg}"
            );
        }
        let msg = gen_(Maneuver::FzUp, Strength::FractionOfMax(1e308))
            .expect_err("1e308")
            .to_string();
        assert!(msg.contains("1e308"), "{msg}");
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for s in [Strength::FractionOfMax(v), Strength::Value(v)] {
                let e = gen_(Maneuver::Mx, s).expect_err("non-finite");
                assert!(matches!(e, ManeuverError::NonFinite { .. }), "{e}");
                assert!(e.to_string().contains("maneuver mx"), "{e}");
            }
        }
        // The bound itself is accepted (and reduced by the rig limits where needed).
        for m in Maneuver::ALL {
            let g = gen_(m, Strength::FractionOfMax(MAX_STRENGTH_FRACTION))
                .unwrap_or_else(|e| panic!("{m} at the bound: {e}"));
            assert!(g.applied_scale > 0.0, "{m}");
            assert_ne!(g.wingbeat, periodic_closure(&model.global).unwrap(), "{m}");
        }
    }

    #[test]
    fn limits_leaving_nothing_are_an_error_not_the_global_wingbeat() {
        let model = ManeuverModel::seed_default();
        // A stroke limit just above the global wingbeat's own peak: no scale of F_z up fits.
        let global = model.global.clone();
        let peak = Wing::BOTH
            .iter()
            .map(|&w| peak_abs(&global, w, Angle::Stroke, 512))
            .fold(0.0, f64::max);
        let opts = GenerateOptions {
            limits: Some(RigLimits {
                stroke_max_rad: peak * (1.0 + 1e-12),
                ..RigLimits::default()
            }),
            ..raw()
        };
        let e = model
            .generate(
                &ManeuverRequest::single(Maneuver::FzUp, Strength::FractionOfMax(1.0)),
                &opts,
            )
            .expect_err("nothing left");
        assert!(
            matches!(e, ManeuverError::NothingLeftWithinLimits { .. }),
            "{e}"
        );
        let msg = e.to_string();
        assert!(msg.contains("fz_up") && msg.contains("stroke"), "{msg}");
        // Limits beyond a half turn (stroke) or a quarter turn (deviation) are refused.
        for lim in [
            RigLimits::from_degrees(181.0, 30.0),
            RigLimits::from_degrees(90.0, 91.0),
        ] {
            let e = model
                .generate(
                    &ManeuverRequest::single(Maneuver::FzUp, Strength::FractionOfMax(0.5)),
                    &GenerateOptions {
                        limits: Some(lim),
                        ..raw()
                    },
                )
                .expect_err("limit out of range");
            assert!(matches!(e, ManeuverError::InvalidLimit { .. }), "{e}");
        }
    }

    #[test]
    fn series_spans_zero_to_factor() {
        let model = ManeuverModel::seed_default();
        let s = model
            .series(Maneuver::FxBack, 20, Variant::Full, &raw())
            .unwrap();
        assert_eq!(s.len(), 20);
        assert_eq!(s[0].wingbeat, model.global);
        let t = model.table(Maneuver::FxBack).unwrap();
        assert_relative_eq!(
            s[19].requested[0].1,
            1.2 * t.range.max,
            max_relative = 1e-12
        );
    }

    #[test]
    fn closed_generation_is_continuous_limited_and_superposes() {
        let model = ManeuverModel::seed_default();
        let opts = GenerateOptions::default();
        let g = model
            .generate(
                &ManeuverRequest::single(Maneuver::FzUp, Strength::FractionOfMax(1.2)),
                &opts,
            )
            .unwrap();
        assert!(g.closed);
        assert!(g.wingbeat.max_jump(0) < 1e-9, "{}", g.wingbeat.max_jump(0));
        let hit = g.limited_by.expect("F_z up at 1.2 F*max exceeds 90°");
        assert!(g.applied_scale < 1.0);
        for w in Wing::BOTH {
            assert!(peak_abs(&g.wingbeat, w, Angle::Stroke, 512) <= hit.limit_rad);
        }
        // The closure is linear in the coefficients: superposition survives it.
        let free = GenerateOptions {
            limits: None,
            ..opts
        };
        let gen_ = |c: Vec<(Maneuver, Strength)>| {
            model
                .generate(
                    &ManeuverRequest {
                        components: c,
                        variant: Variant::Full,
                    },
                    &free,
                )
                .unwrap()
                .wingbeat
        };
        let z = gen_(vec![(Maneuver::Fy, Strength::Value(0.0))]);
        let a = gen_(vec![(Maneuver::Fy, Strength::Value(0.2e-4))]);
        let b = gen_(vec![(Maneuver::MyUp, Strength::Value(0.1e-4))]);
        let ab = gen_(vec![
            (Maneuver::Fy, Strength::Value(0.2e-4)),
            (Maneuver::MyUp, Strength::Value(0.1e-4)),
        ]);
        for w in Wing::BOTH {
            for an in Angle::ALL {
                for s in [Stroke::Down, Stroke::Up] {
                    let (zc, ac, bc, abc) = (
                        z.coeffs(w, an).get(s),
                        a.coeffs(w, an).get(s),
                        b.coeffs(w, an).get(s),
                        ab.coeffs(w, an).get(s),
                    );
                    for i in 0..zc.len() {
                        assert_relative_eq!(
                            abc[i] - zc[i],
                            (ac[i] - zc[i]) + (bc[i] - zc[i]),
                            epsilon = 1e-9
                        );
                    }
                }
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// Deviation is linear in the strengths and mirroring flips asymmetric maneuvers.
        #[test]
        fn deviation_linear_and_mirrored(x in -1.5f64..1.5, y in -1.5f64..1.5, k in 0usize..3) {
            let model = ManeuverModel::seed_default();
            let m = [Maneuver::Fy, Maneuver::Mx, Maneuver::Mz][k];
            let fmax = model.table(m).unwrap().range.max;
            let fz = model.table(Maneuver::FzUp).unwrap().range.max;
            let (vx, vy) = (x * fmax, y.abs() * fz);
            let d1 = model.deviation(&[(m, vx)]).unwrap();
            let d2 = model.deviation(&[(Maneuver::FzUp, vy)]).unwrap();
            let d12 = model.deviation(&[(m, vx), (Maneuver::FzUp, vy)]).unwrap();
            let dm = model.deviation(&[(m, -vx)]).unwrap();
            for w in Wing::BOTH {
                for an in Angle::ALL {
                    for s in [Stroke::Down, Stroke::Up] {
                        let (a, b, ab) = (d1.get(w).get(an).get(s), d2.get(w).get(an).get(s), d12.get(w).get(an).get(s));
                        let mir = dm.get(w.other()).get(an).get(s);
                        for i in 0..a.len() {
                            proptest::prop_assert!((ab[i] - a[i] - b[i]).abs() < 1e-12);
                            proptest::prop_assert!((mir[i] - a[i]).abs() < 1e-12);
                        }
                    }
                }
            }
        }
    }
}
