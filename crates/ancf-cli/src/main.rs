//! `ancf`: statics of pneumatic soft continuum robots from the command line.
//!
//! Thin on purpose: argument definitions and dispatch; the work is in the `ancf_cli` library.
//! Errors are printed as one `error: …` line and exit code 1 (never a panic or the `Debug`
//! form of an error).

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use ancf_cli::forward::{self, Actuation, ForwardRequest};
use ancf_cli::{one_line_error, plot, robot_file};
use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};

#[derive(Parser, Debug)]
#[command(
    name = "ancf",
    version,
    about = "Statics of planar pneumatic soft continuum robots (ANCF model)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Equilibrium shape and tip pose under given pressures or torques.
    Forward(ForwardArgs),
    /// Robot files.
    Robot(RobotArgs),
    /// Feedforward pressures along a trajectory of tip targets (inverse statics, point by point).
    Track(ancf_cli::track::TrackArgs),
    /// Predicted tip path of a pressure sequence (forward statics, warm-started row by row).
    Replay(ancf_cli::replay::ReplayArgs),
    /// Reachable tip area and boundary by Monte Carlo over the pressure box, per payload.
    Workspace(ancf_cli::workspace::WorkspaceArgs),
    /// Section parameters (EI, chamber coefficients) from bench tests.
    Identify(ancf_cli::identify::IdentifyArgs),
    /// Stream a pressure sequence (the CSV `ancf track` writes) to the regulator board, then vent.
    Send(ancf_cli::device::SendArgs),
    /// The regulator board: status, vent, or set and hold pressures.
    Device(ancf_cli::device::DeviceArgs),
}

#[derive(Args, Debug)]
#[command(group(
    clap::ArgGroup::new("actuation")
        .required(true)
        .args(["pressures_kpa", "torques_n_m"])
))]
struct ForwardArgs {
    /// Robot file (TOML); the built-in robot of the paper if left out.
    #[arg(long, value_name = "FILE")]
    robot: Option<PathBuf>,
    /// Signed pressure per section, kPa (+ feeds chamber 1, - chamber 2), e.g. -100,50.
    #[arg(
        long,
        value_name = "P1,P2,...",
        value_delimiter = ',',
        allow_hyphen_values = true,
        num_args = 1
    )]
    pressures_kpa: Option<Vec<f64>>,
    /// Torque per section, N·m (positive bends counter-clockwise), e.g. 0.1,-0.05.
    #[arg(
        long = "torques-n-m",
        value_name = "M1,M2,...",
        value_delimiter = ',',
        allow_hyphen_values = true,
        num_args = 1
    )]
    torques_n_m: Option<Vec<f64>>,
    /// Mass hanging at the tip, kg.
    #[arg(
        long,
        value_name = "M",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    payload_kg: f64,
    /// Base angle, degrees counter-clockwise from +x (replaces the robot's; -90 hangs down).
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    base_angle_deg: Option<f64>,
    /// Print one JSON object instead of the text report.
    #[arg(long)]
    json: bool,
    /// Also draw the backbone into this SVG file.
    #[arg(long, value_name = "FILE")]
    svg: Option<PathBuf>,
}

#[derive(Args, Debug)]
#[command(group(clap::ArgGroup::new("what").required(true).args(["print_default"])))]
struct RobotArgs {
    /// Print the built-in robot as a commented robot file (a valid `--robot` input).
    #[arg(long)]
    print_default: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line_error(&e));
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Forward(args) => run_forward(args),
        Command::Track(args) => ancf_cli::track::run(args),
        Command::Replay(args) => ancf_cli::replay::run(args),
        Command::Workspace(args) => ancf_cli::workspace::run(args),
        Command::Identify(args) => ancf_cli::identify::run(args),
        Command::Send(args) => ancf_cli::device::run_send(args),
        Command::Device(args) => ancf_cli::device::run_device(args),
        Command::Robot(args) => {
            if args.print_default {
                emit(&robot_file::default_robot_toml())?;
            }
            Ok(())
        }
    }
}

fn run_forward(args: ForwardArgs) -> Result<()> {
    let (robot, robot_label) = match &args.robot {
        Some(path) => (robot_file::load(path)?, path.display().to_string()),
        None => (
            ancf_core::Robot::paper(),
            "built-in paper robot (`ancf robot --print-default`)".to_string(),
        ),
    };
    let actuation = match (args.pressures_kpa, args.torques_n_m) {
        (Some(p), None) => Actuation::PressuresKpa(p),
        (None, Some(m)) => Actuation::TorquesNm(m),
        // clap's ArgGroup guarantees exactly one.
        _ => anyhow::bail!("give exactly one of --pressures-kpa and --torques-n-m"),
    };
    let result = forward::solve(&ForwardRequest {
        robot,
        robot_label,
        actuation,
        payload_kg: args.payload_kg,
        base_angle_deg: args.base_angle_deg,
    })?;
    if let Some(path) = &args.svg {
        write_svg(path, &result)?;
    }
    let stretch = result.solution.config.max_stretch();
    if stretch > forward::STRETCH_WARNING {
        eprintln!(
            "warning: the backbone stretches by up to {:.1} %: the loads are far outside the nearly inextensible robot the model stands for",
            stretch * 100.0
        );
    }
    if args.json {
        let mut text = serde_json::to_string(&result.to_json())?;
        text.push('\n');
        emit(&text)
    } else {
        emit(&result.to_text())
    }
}

fn write_svg(path: &Path, result: &forward::ForwardResult) -> Result<()> {
    let title = result.title();
    let svg = plot::backbone_svg(&plot::BackbonePlot {
        robot: &result.robot,
        nodes: result.solution.config.nodes(),
        payload_kg: result.payload_kg,
        title: &title,
    })?;
    std::fs::write(path, svg).with_context(|| format!("cannot write SVG file {}", path.display()))
}

/// Writes to stdout without panicking on a closed pipe.
fn emit(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .context("cannot write to standard output")
}
