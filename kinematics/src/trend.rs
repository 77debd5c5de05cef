//! The seed's maneuver and trend-table data types, shared by the loader ([`crate::seed`]) and
//! the maneuvering model ([`crate::maneuver`]), which re-exports them: the eight maneuvers and
//! their axes, the trend tables of Appendices D and E with their status, repairs and range, and
//! the provenance of a seed data set.

use std::fmt;

use crate::wingbeat::{PerAngle, PerWing, WingCoeffs};

/// Which force or moment axis of the stroke-plane frame a maneuver acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    /// Force along x (forward).
    ForceX,
    /// Force along y.
    ForceY,
    /// Force along z (down; F_z up has F* < 0).
    ForceZ,
    /// Moment about x (roll).
    MomentX,
    /// Moment about y (pitch; pitch-up has M* > 0).
    MomentY,
    /// Moment about z (yaw).
    MomentZ,
}

impl Axis {
    /// `true` for the force axes (the strength is F*), `false` for moments (M*).
    pub fn is_force(self) -> bool {
        matches!(self, Axis::ForceX | Axis::ForceY | Axis::ForceZ)
    }
}

/// The eight maneuvers with a trend table in the seed (§9.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Maneuver {
    /// Force forward along x (F* > 0), symmetric.
    FxForward,
    /// Force backward along x (F* < 0), symmetric.
    FxBack,
    /// Side force along y (F* > 0 in the tables; the other side is mirrored), asymmetric.
    Fy,
    /// Upward force (F* < 0: z points down), symmetric.
    FzUp,
    /// Roll moment (M* > 0 in the tables; the other side is mirrored), asymmetric.
    Mx,
    /// Pitch-up moment (M* > 0), symmetric.
    MyUp,
    /// Pitch-down moment (M* < 0), symmetric.
    MyDown,
    /// Yaw moment (M* > 0 in the tables; the other side is mirrored), asymmetric.
    Mz,
}

impl Maneuver {
    /// All eight, in the order of the brief.
    pub const ALL: [Maneuver; 8] = [
        Maneuver::FxForward,
        Maneuver::FxBack,
        Maneuver::Fy,
        Maneuver::FzUp,
        Maneuver::Mx,
        Maneuver::MyUp,
        Maneuver::MyDown,
        Maneuver::Mz,
    ];

    /// File and key name: `fx_forward`, `fx_back`, `fy`, `fz_up`, `mx`, `my_up`, `my_down`, `mz`.
    pub fn name(self) -> &'static str {
        match self {
            Maneuver::FxForward => "fx_forward",
            Maneuver::FxBack => "fx_back",
            Maneuver::Fy => "fy",
            Maneuver::FzUp => "fz_up",
            Maneuver::Mx => "mx",
            Maneuver::MyUp => "my_up",
            Maneuver::MyDown => "my_down",
            Maneuver::Mz => "mz",
        }
    }

    /// The seed's caption (`F_x forward`, …).
    pub fn caption(self) -> &'static str {
        match self {
            Maneuver::FxForward => "F_x forward",
            Maneuver::FxBack => "F_x back",
            Maneuver::Fy => "F_y",
            Maneuver::FzUp => "F_z up",
            Maneuver::Mx => "M_x",
            Maneuver::MyUp => "M_y up",
            Maneuver::MyDown => "M_y down",
            Maneuver::Mz => "M_z",
        }
    }

    /// The maneuver of a [`Maneuver::name`], if there is one
    /// (`crate::maneuver::Maneuver::from_name` gives the error).
    pub fn parse(name: &str) -> Option<Maneuver> {
        Maneuver::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The force or moment axis.
    pub fn axis(self) -> Axis {
        match self {
            Maneuver::FxForward | Maneuver::FxBack => Axis::ForceX,
            Maneuver::Fy => Axis::ForceY,
            Maneuver::FzUp => Axis::ForceZ,
            Maneuver::Mx => Axis::MomentX,
            Maneuver::MyUp | Maneuver::MyDown => Axis::MomentY,
            Maneuver::Mz => Axis::MomentZ,
        }
    }

    /// Sign of F*/M* covered by the trend table: +1 or −1 (stroke-plane frame, x forward,
    /// z down).
    pub fn direction(self) -> f64 {
        match self {
            Maneuver::FxBack | Maneuver::FzUp | Maneuver::MyDown => -1.0,
            _ => 1.0,
        }
    }

    /// `true` for symmetric maneuvers (one trend column per angle for both wings).
    pub fn symmetric(self) -> bool {
        !matches!(self, Maneuver::Fy | Maneuver::Mx | Maneuver::Mz)
    }

    /// `"F*"` or `"M*"`.
    pub fn quantity(self) -> &'static str {
        if self.axis().is_force() { "F*" } else { "M*" }
    }
}

impl fmt::Display for Maneuver {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which appendix of the seed a trend table comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Appendix {
    /// Appendix D: the chapter-9 model (built with the erroneous rotational force).
    D,
    /// Appendix E: the corrected chapter-10 model.
    E,
}

impl Appendix {
    /// `"D"` or `"E"`.
    pub fn letter(self) -> &'static str {
        match self {
            Appendix::D => "D",
            Appendix::E => "E",
        }
    }
}

/// State of a table in the seed text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableStatus {
    /// Transcribed verbatim.
    Ok,
    /// Entries or header scales repaired (listed in [`TrendTable::repairs`]).
    Repaired,
    /// Not usable (OCR damage or a defect of the seed); substituted in the default model.
    Damaged,
}

/// One documented repair of a printed table.
#[derive(Debug, Clone, PartialEq)]
pub struct Repair {
    /// Where (wing, angle, seed line or header).
    pub location: String,
    /// What is printed.
    pub printed: String,
    /// What is used.
    pub used: String,
    /// Why.
    pub reason: String,
}

/// The range of a maneuver's non-dimensional force or moment in the seed's data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrendRange {
    /// Largest F* or M* (signed, dimensionless) of the maneuver group: `max_printed·10^exp`.
    pub max: f64,
    /// The seed's strongest wingbeat as a multiple of `max` (1.2, reduced for rig limits).
    pub factor: f64,
    /// The factor before rig-limit reduction (1.2).
    pub factor_unlimited: f64,
}

/// Trend lines `b` of one maneuver: `Δa = b·F*` (rad per unit F* or M*).
#[derive(Debug, Clone, PartialEq)]
pub struct TrendTable {
    /// The maneuver.
    pub maneuver: Maneuver,
    /// Source appendix.
    pub appendix: Appendix,
    /// Transcription status.
    pub status: TableStatus,
    /// True slopes per wing, angle and stroke (rad per unit F*/M*): printed × scale. For
    /// symmetric maneuvers both wings hold the same column.
    pub b: PerWing<WingCoeffs>,
    /// The printed numbers (as in the seed, after documented repairs).
    pub printed: PerWing<WingCoeffs>,
    /// Header scale used per wing and angle (b = printed × scale).
    pub scale: PerWing<PerAngle<f64>>,
    /// Header scale as printed per wing and angle.
    pub scale_printed: PerWing<PerAngle<f64>>,
    /// Sample size printed under the table (None if not printed).
    pub sample_size: Option<usize>,
    /// Sample size stated in the prose (§9.2 or §10.2).
    pub sample_size_prose: usize,
    /// Maximum F*/M* and the seed's factor.
    pub range: TrendRange,
    /// Where the table is in the seed.
    pub provenance: Provenance,
    /// Documented repairs.
    pub repairs: Vec<Repair>,
    /// For damaged tables: what is wrong.
    pub defect: Option<String>,
    /// The file it was loaded from.
    pub file: String,
}

/// A trend-table file that could not be used (damaged, counts wrong).
#[derive(Debug, Clone, PartialEq)]
pub struct DamagedTable {
    /// The maneuver.
    pub maneuver: Maneuver,
    /// The appendix of the damaged table.
    pub appendix: Appendix,
    /// What is wrong with it.
    pub defect: String,
    /// The appendix to take instead.
    pub substitute: Appendix,
    /// The table, if its coefficient arrays are complete (e.g. App. E M_x, a copy defect).
    pub table: Option<TrendTable>,
    /// The file.
    pub file: String,
}

/// A loaded trend-table file.
#[derive(Debug, Clone, PartialEq)]
pub enum TrendFile {
    /// A usable table.
    Usable(TrendTable),
    /// A damaged table with the appendix to substitute.
    Damaged(DamagedTable),
}

/// Where a data set comes from in the seed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Provenance {
    /// The document (title, year).
    pub document: String,
    /// The seed text file name.
    pub seed_file: String,
    /// The table number and caption as printed.
    pub table: String,
    /// The thesis section or appendix.
    pub section: String,
    /// First and last seed line of the table.
    pub seed_lines: Vec<usize>,
    /// Units of the coefficients.
    pub units: String,
    /// Free-form remarks (transcription, repairs).
    pub notes: String,
}
