//! One regulator per chamber (a spatial robot): `Client::connect_channels` accepts a board
//! with at least as many channels as the robot has chambers and refuses one with fewer
//! before anything is sent (the board vented); the chambers' limits apply, and the
//! channels beyond them can only be commanded to zero (never a partial command).

use std::time::Duration;

use ancf_hw::client::{Client, ClientConfig, ClientError, LimitSource};
use ancf_hw::device::DeviceConfig;
use ancf_hw::sim::{SimLink, SimOptions};

fn board(channels: u8) -> (SimLink, ancf_hw::sim::SimHandle) {
    SimLink::new(SimOptions {
        device: DeviceConfig {
            sections: channels,
            ..DeviceConfig::default()
        },
        ..SimOptions::default()
    })
}

/// Six chambers at 200 kPa, except chamber 5 at 150 kPa.
const LIMITS_PA: [f64; 6] = [200e3, 200e3, 200e3, 200e3, 150e3, 200e3];

#[test]
fn eight_channels_drive_six_chambers() {
    let (link, handle) = board(8);
    let mut c = Client::connect_channels(link, ClientConfig::default(), &LIMITS_PA).unwrap();
    assert_eq!(c.info().sections, 8);
    let sent = c
        .set_pressures_kpa(&[120.0, 0.0, 35.5, 0.0, 150.0, 10.0, 0.0, 0.0])
        .unwrap();
    assert_eq!(sent.as_slice(), &[1200, 0, 355, 0, 1500, 100, 0, 0]);
    c.hold(Duration::from_millis(400), &|| false).unwrap();
    assert_eq!(handle.output_hpa(0), 1200);
    assert_eq!(handle.output_hpa(4), 1500);
    // A chamber's own limit (chamber 5: 150 kPa), and nothing on the channels beyond the
    // chambers: refused before sending.
    let n = handle.sent_sets().len();
    match c.check_pressures_kpa(&[0.0, 0.0, 0.0, 0.0, 150.1, 0.0, 0.0, 0.0]) {
        Err(ClientError::AboveLimit {
            section: 4,
            source: LimitSource::Robot,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    let e = c
        .set_pressures_kpa(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 5.0])
        .unwrap_err();
    assert!(
        matches!(e, ClientError::AboveLimit { section: 7, .. }),
        "{e}"
    );
    // Six values for eight channels: refused (the command is always whole).
    let e = c.set_pressures_kpa(&[1.0; 6]).unwrap_err();
    assert!(
        matches!(
            e,
            ClientError::WrongCount {
                given: 6,
                sections: 8
            }
        ),
        "{e}"
    );
    assert_eq!(handle.sent_sets().len(), n, "nothing more was sent");
    c.close().unwrap();
    assert!((0..8).all(|i| handle.target_hpa(i) == 0));
}

#[test]
fn two_channels_are_refused_for_six_chambers_before_any_pressure() {
    let (link, handle) = board(2);
    let e = Client::connect_channels(link, ClientConfig::default(), &LIMITS_PA).unwrap_err();
    assert!(
        matches!(
            e,
            ClientError::TooFewChannels {
                device: 2,
                chambers: 6
            }
        ),
        "{e}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("2 channels") && msg.contains("6 chambers"),
        "{msg}"
    );
    assert!(handle.sent_sets().is_empty(), "no pressure was sent");
    assert!((0..2).all(|i| handle.target_hpa(i) == 0));
    // Exactly as many channels as chambers is enough.
    let (link, _) = board(6);
    let c = Client::connect_channels(link, ClientConfig::default(), &LIMITS_PA).unwrap();
    assert_eq!(c.info().sections, 6);
}
