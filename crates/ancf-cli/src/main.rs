//! `ancf`: statics of pneumatic soft continuum robots from the command line.
//!
//! Thin on purpose: the commands and dispatch; the work is in the `ancf_cli` library.
//! Errors are printed as one `error: …` line and exit code 1 (never a panic or the `Debug`
//! form of an error).

use std::process::ExitCode;

use ancf_cli::common::emit;
use ancf_cli::{
    calibrate, device, forward, identify, one_line_error, replay, robot_file, spatial_track, track,
    workspace,
};
use anyhow::Result;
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
    Forward(forward::ForwardArgs),
    /// Robot files.
    Robot(RobotFileArgs),
    /// Pressures that put the tip at one target: x,y (planar robot) or x,y,z (spatial robot).
    Inverse(spatial_track::InverseArgs),
    /// Feedforward pressures along a trajectory of tip targets (inverse statics, point by point).
    Track(track::TrackArgs),
    /// Predicted tip path of a pressure sequence (forward statics, warm-started row by row).
    Replay(replay::ReplayArgs),
    /// Reachable tip area and boundary by Monte Carlo over the pressure box, per payload.
    Workspace(workspace::WorkspaceArgs),
    /// Section parameters (EI, chamber coefficients) from bench tests.
    Identify(identify::IdentifyArgs),
    /// Stream a pressure sequence (the CSV `ancf track` writes) to the regulator board, then vent.
    Send(device::SendArgs),
    /// The regulator board: status, vent, or set and hold pressures.
    Device(device::DeviceArgs),
    /// Live control: targets as they arrive (stdin or a FIFO), solved and sent at once, one line out each.
    Follow(ancf_cli::follow::FollowArgs),
    /// Fit the model's parameters to measured static poses (motion capture), with uncertainty.
    Calibrate(calibrate::CalibrateArgs),
}

#[derive(Args, Debug)]
#[command(group(clap::ArgGroup::new("what").required(true).args(["print_default"])))]
struct RobotFileArgs {
    /// Print the built-in robot as a commented robot file (a valid `--robot` input).
    #[arg(long)]
    print_default: bool,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return ancf_cli::usage_error(e),
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if ancf_cli::output::is_closed_pipe(&e) => ancf_cli::output::exit_closed_pipe(),
        Err(e) => {
            eprintln!("error: {}", one_line_error(&e));
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Forward(args) => forward::run(args),
        Command::Inverse(args) => spatial_track::run_inverse(args),
        Command::Track(args) => track::run(args),
        Command::Replay(args) => replay::run(args),
        Command::Workspace(args) => workspace::run(args),
        Command::Identify(args) => identify::run(args),
        Command::Send(args) => device::run_send(args),
        Command::Device(args) => device::run_device(args),
        Command::Follow(args) => ancf_cli::follow::run(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::Robot(args) => {
            if args.print_default {
                emit(&robot_file::default_robot_toml())?;
            }
            Ok(())
        }
    }
}
