//! Command-line types (clap). The commands that run them live in [`crate::commands`].

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// Drive the RoboFly (or its simulator): maneuver wingbeats, quasi-steady predictions,
/// dynamic scaling, fits of recorded kinematics, and validation against the seed thesis.
#[derive(Debug, Parser)]
#[command(name = "robofly", version, about, long_about = None)]
pub struct Cli {
    /// Log filter (tracing `EnvFilter` syntax), e.g. `info` or `robofly=debug`. The DDS
    /// library's own messages are off by default (`rustdds=warn` turns them on).
    #[arg(
        long,
        global = true,
        env = "ROBOFLY_LOG",
        default_value = "warn,rustdds=off,ros2_client::service::wrappers=error"
    )]
    pub log: String,
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Write a maneuver wingbeat (coefficients and sampled angles).
    Maneuver(ManeuverArgs),
    /// Quasi-steady loads of a wingbeat at fly or robot scale, per sample and averaged.
    Predict(PredictArgs),
    /// The dynamic scaling table between the fly in air and the robot in oil.
    Scale(ScaleArgs),
    /// Fit a polynomial wingbeat to a CSV of angles against time.
    Fit(FitArgs),
    /// Check the seed's published figures: weight support, angles of attack, maneuver F*/M*.
    ValidateSeed(ValidateSeedArgs),
    /// Run a maneuver sweep against the built-in simulated rig over ROS 2, record and report.
    Sweep(SweepArgs),
    /// Inspect or repair a recording (rosbag2 folder).
    Bag(BagArgs),
}

/// `robofly bag`.
#[derive(Debug, Args)]
pub struct BagArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: BagCommand,
}

/// The `robofly bag` subcommands.
#[derive(Debug, Subcommand)]
pub enum BagCommand {
    /// Files, topics, counts, time range, metadata records, attachments and whether the bag
    /// is complete (cheap: reads the summary of finished files).
    Info(BagInfoArgs),
    /// Recover a bag whose writer died: rewrite every damaged .mcap with all its complete
    /// records (the original is kept as `<file>.damaged`) and rewrite metadata.yaml.
    Repair(BagRepairArgs),
}

/// `robofly bag info`.
#[derive(Debug, Args)]
pub struct BagInfoArgs {
    /// The bag folder (or one .mcap file).
    pub bag: PathBuf,
    /// Exit with an error if the bag is not complete.
    #[arg(long)]
    pub check: bool,
}

/// `robofly bag repair`.
#[derive(Debug, Args)]
pub struct BagRepairArgs {
    /// The bag folder.
    pub bag: PathBuf,
}

/// `robofly sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Sweep definition (TOML).
    #[arg(default_value = "config/sweeps/default.toml")]
    pub sweep: PathBuf,
    /// Output folder: `bag/` (rosbag2), `report.md`, `results.csv`, `results.json`, one SVG
    /// plot per maneuver. Default: `runs/<sweep name>-<UTC time>`.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Use the host's network namespace. By default a ROS 2 sweep re-executes itself in a
    /// private network namespace with only the loopback, so no DDS packet leaves the machine.
    #[arg(long)]
    pub host_network: bool,
    /// Continue an interrupted run in DIR: rerun only the conditions that are not complete,
    /// with the run's own saved definition (`DIR/sweep.toml`, `DIR/rig.toml`).
    #[arg(long, value_name = "DIR", conflicts_with = "out")]
    pub resume: Option<PathBuf>,
}

/// Output format of a wingbeat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum WingbeatFormat {
    /// Coefficients as TOML (the format `--wingbeat FILE` reads back).
    Toml,
    /// Coefficients as JSON (also readable by `--wingbeat FILE`).
    Json,
    /// Sampled angles (degrees) and their rates as CSV.
    Csv,
}

/// Which trend tables of the seed to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelChoice {
    /// Appendix E, the corrected chapter-10 model (default).
    E,
    /// Appendix D, the chapter-9 model.
    D,
}

/// Which angles a maneuver deviation is applied to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum VariantChoice {
    /// All three angles (the full maneuver).
    All,
    /// Only the stroke angle φ; θ and η stay at the global average.
    StrokeOnly,
    /// Only the deviation angle θ.
    DeviationOnly,
    /// Only the rotation angle η.
    RotationOnly,
}

/// Where the wingbeat to evaluate comes from.
#[derive(Debug, Clone, Args)]
pub struct WingbeatSource {
    /// A wingbeat file written by `robofly maneuver` or `robofly fit` (TOML or JSON).
    #[arg(long, value_name = "FILE", conflicts_with = "maneuver")]
    pub wingbeat: Option<PathBuf>,
    /// Generate a maneuver instead, as `NAME=VALUE[,NAME=VALUE...]`, VALUE a fraction of the
    /// maneuver's maximum (`fz_up=0.5`) or an absolute F*/M* with a `*` suffix
    /// (`fz_up=0.12*`). Several terms superpose linearly. Without either option: the seed's
    /// global average wingbeat.
    #[arg(long, value_name = "SPEC")]
    pub maneuver: Option<String>,
    /// Trend tables to use for `--maneuver`.
    #[arg(long, value_enum, default_value_t = ModelChoice::E)]
    pub model: ModelChoice,
    /// Apply the deviation to one angle only (the seed's §10.1 contribution runs).
    #[arg(long, value_enum, default_value_t = VariantChoice::All)]
    pub variant: VariantChoice,
    /// Rig limit of |φ| (degrees); a maneuver exceeding it is scaled down, not clipped.
    #[arg(long, default_value_t = 90.0)]
    pub max_stroke_deg: f64,
    /// Rig limit of |θ| (degrees).
    #[arg(long, default_value_t = 30.0)]
    pub max_deviation_deg: f64,
}

/// `robofly maneuver`.
#[derive(Debug, Args)]
pub struct ManeuverArgs {
    /// The wingbeat (default: the global average wingbeat).
    #[command(flatten)]
    pub source: WingbeatSource,
    /// Output format.
    #[arg(long, value_enum, default_value_t = WingbeatFormat::Toml)]
    pub format: WingbeatFormat,
    /// Samples per wingbeat for `--format csv`.
    #[arg(long, default_value_t = 200)]
    pub samples: usize,
    /// Output file (default: standard output).
    #[arg(long, short)]
    pub output: Option<PathBuf>,
}

/// Scale at which to evaluate loads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ScaleChoice {
    /// The fruit fly in air (3 mm wing, 189 Hz unless the wingbeat says otherwise).
    Fly,
    /// The RoboFly in mineral oil (230 mm wing) at its Reynolds-matched frequency.
    Robot,
}

/// `robofly predict`.
#[derive(Debug, Args)]
pub struct PredictArgs {
    /// The wingbeat (default: the global average wingbeat).
    #[command(flatten)]
    pub source: WingbeatSource,
    /// Fly or robot scale.
    #[arg(long, value_enum, default_value_t = ScaleChoice::Fly)]
    pub scale: ScaleChoice,
    /// Samples per wingbeat.
    #[arg(long, default_value_t = 1000)]
    pub samples: usize,
    /// Blade elements per wing.
    #[arg(long, default_value_t = 50)]
    pub elements: usize,
    /// Translational force only (leave out the rotational term).
    #[arg(long)]
    pub translational_only: bool,
    /// Per-sample CSV of forces and moments (default: only the wingbeat average is printed).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Print the averages as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `robofly scale`.
#[derive(Debug, Args)]
pub struct ScaleArgs {
    /// Robot operating frequency (Hz); default: the Reynolds-matched frequency.
    #[arg(long)]
    pub robot_frequency_hz: Option<f64>,
    /// Fly wingbeat frequency (Hz).
    #[arg(long, default_value_t = 189.0)]
    pub fly_frequency_hz: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `robofly fit`.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// CSV with a header: `t_s` and the angle columns `left_stroke_deg`, `left_deviation_deg`,
    /// `left_rotation_deg`, `right_…` (or `…_rad`). Lines starting with `#` are comments.
    pub input: PathBuf,
    /// Times (s) of the stroke reversals, comma separated, starting with the start of the
    /// first downstroke; alternately start of upstroke and start of downstroke.
    #[arg(long, value_delimiter = ',', required = true)]
    pub boundaries: Vec<f64>,
    /// Polynomial order of φ, θ, η.
    #[arg(long, value_delimiter = ',', default_values_t = [10usize, 12, 14])]
    pub orders: Vec<usize>,
    /// Also write the weighted average of the fitted wingbeats, periodically closed.
    #[arg(long)]
    pub average: bool,
    /// Format of the wingbeat files: `toml` or `json`.
    #[arg(long, value_enum, default_value_t = WingbeatFormat::Toml)]
    pub format: WingbeatFormat,
    /// Directory to write `wingbeat_000.toml`, … and `average.toml` into (created if missing).
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out_dir: PathBuf,
}

/// `robofly validate-seed`.
#[derive(Debug, Args)]
pub struct ValidateSeedArgs {
    /// Write the report as Markdown to this file as well (e.g. docs/validation.md).
    #[arg(long, value_name = "FILE")]
    pub markdown: Option<PathBuf>,
    /// Samples per wingbeat.
    #[arg(long, default_value_t = 1000)]
    pub samples: usize,
    /// Blade elements per wing.
    #[arg(long, default_value_t = 50)]
    pub elements: usize,
}
