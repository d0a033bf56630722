//! The CiA 402 profile on the in-memory bus against simulated drives: bring-up, wire bytes,
//! scaling, every watchdog and fault, halt versus quick stop, reset.

use planner_scorpion2_can::cia402::device::Cia402Device;
use planner_scorpion2_can::cia402::{DriveState, controlword};
use planner_scorpion2_can::{Config, Crawler, Simulated};
use planner_sdk::{Drive, DriveStatus, WheelSpeeds};
use serde_json::json;
use std::time::Duration;

const CRAWLER: Crawler = Crawler {
    wheel_radius: 0.03,
    counts_per_rev: 1024.0,
};

fn config(extra: serde_json::Value) -> Config {
    let mut c = json!({
        "interface": "sim",
        "profile": "cia402",
        "cia402": {
            "nodes": [
                {"node_id": 1, "side": "left"},
                {"node_id": 2, "side": "right", "invert": true}
            ]
        }
    });
    for (k, v) in extra.as_object().unwrap() {
        if k == "sim" {
            c["sim"] = v.clone();
        } else {
            c["cia402"][k] = v.clone();
        }
    }
    Config::from_json(&c.to_string()).unwrap()
}

fn up(extra: serde_json::Value) -> Simulated {
    let mut s = Simulated::new(&config(extra), CRAWLER, None);
    s.enable().expect("bring-up");
    s
}

fn speeds(left: f64, right: f64) -> WheelSpeeds {
    WheelSpeeds { left, right }
}

/// Runs `n` cycles of 20 ms at these speeds; the first error is returned.
fn drive(s: &mut Simulated, w: WheelSpeeds, n: usize) -> Result<(), String> {
    for _ in 0..n {
        s.encoders().map_err(|e| e.to_string())?;
        s.command(w, 0.02).map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn state(s: &Simulated, dev: usize) -> DriveState {
    s.bus.with_device(dev, |d: &mut Cia402Device| d.state())
}

#[test]
fn bring_up_resets_configures_starts_and_enables_every_node() {
    let s = up(json!({}));
    let t: Vec<String> = s
        .bus
        .traffic()
        .iter()
        .filter(|t| t.from == planner_scorpion2_can::memory::Origin::Host)
        .map(|t| t.frame.to_string())
        .collect();
    assert_eq!(t[0], "000#8200", "NMT reset communication first");
    let pos = |f: &str| {
        t.iter()
            .position(|x| x == f)
            .unwrap_or_else(|| panic!("{f} not sent"))
    };
    // Heartbeat producer 100 ms, consumer of node 0x7F at 350 ms, profile velocity mode.
    let hb = pos("601#2B17100064000000");
    let consumer = pos("601#231610015E017F00");
    let mode = pos("601#2F60600003000000");
    let deadline = pos("601#2B001405FA000000");
    let start = pos("000#0100");
    assert!(hb < consumer && consumer < mode && mode < deadline && deadline < start);
    assert!(pos("602#2B17100064000000") < start);
    // RPDO1 remapped the CiA 301 way: invalidated, cleared, entries, count, type, valid again.
    let rpdo = [
        "601#2300140101020080",
        "601#2F00160000000000",
        "601#2300160110004060",
        "601#230016022000FF60",
        "601#2F00160002000000",
        "601#2F001402FF000000",
        "601#2300140101020000",
    ]
    .map(pos);
    assert!(rpdo.windows(2).all(|w| w[0] < w[1]), "{rpdo:?}");
    // The state machine was walked by controlwords: shutdown, switch on, enable operation.
    for dev in 0..2 {
        let cws = s
            .bus
            .with_device(dev, |d: &mut Cia402Device| d.controlwords.clone());
        let steps: Vec<u16> = cws.iter().copied().filter(|&c| c != 0).collect();
        assert_eq!(&steps[..3], &[0x06, 0x07, 0x0F], "node {}", dev + 1);
        assert_eq!(state(&s, dev), DriveState::OperationEnabled);
        assert_eq!(
            s.bus
                .with_device(dev, |d: &mut Cia402Device| d.object(0x1400, 5)),
            250
        );
    }
    // The host heartbeat is on the bus.
    assert!(!s.bus.sent(0x77F).is_empty());
}

#[test]
fn a_known_command_has_known_wire_bytes() {
    let mut s = up(json!({}));
    s.bus.clear_traffic();
    s.command(speeds(0.1, 0.05), 0.02).unwrap();
    // 100 mm/s on a 30 mm wheel with 1024 counts: 543 counts/s; right inverted: −272.
    assert_eq!(
        s.bus.sent(0x201).last().unwrap().to_string(),
        "201#0F001F020000"
    );
    assert_eq!(
        s.bus.sent(0x202).last().unwrap().to_string(),
        "202#0F00F0FEFFFF"
    );
    assert_eq!(s.bus.sent(0x080).last().unwrap().to_string(), "080#");
}

#[test]
fn rpm_units_and_gear_ratio_scale_the_velocity() {
    let c = json!({
        "interface": "sim", "profile": "cia402",
        "cia402": {"nodes": [
            {"node_id": 3, "side": "left", "velocity_unit": "rpm", "gear_ratio": 50.0, "counts_per_rev": 4096.0},
            {"node_id": 4, "side": "right", "velocity_unit": "0.1rpm"}
        ]}
    });
    let mut s = Simulated::new(&Config::from_json(&c.to_string()).unwrap(), CRAWLER, None);
    s.enable().unwrap();
    s.command(speeds(0.1, 0.1), 0.02).unwrap();
    // 0.5305 wheel rev/s × 50 × 60 = 1591.5 rpm → 1592 = 0x638; 318.3 → 318 = 0x13E.
    assert_eq!(
        s.bus.sent(0x203).last().unwrap().to_string(),
        "203#0F0038060000"
    );
    assert_eq!(
        s.bus.sent(0x204).last().unwrap().to_string(),
        "204#0F003E010000"
    );
    drive(&mut s, speeds(0.1, 0.1), 100).unwrap();
    // Encoders come back in the mission's 1024 counts per wheel revolution on both sides.
    let e = s.encoders().unwrap();
    let (l, r) = s.bus.wheel_turns();
    assert!((e.left as f64 - l * 1024.0).abs() <= 20.0, "{e:?} vs {l}");
    assert!((e.right as f64 - r * 1024.0).abs() <= 20.0, "{e:?} vs {r}");
    assert!((e.left - e.right).abs() <= 25, "{e:?}");
}

#[test]
fn encoders_follow_the_wheels_across_the_32_bit_wrap_and_through_inversion() {
    let mut s = up(json!({"sim": {"position_offset": 2_147_483_000i64}}));
    drive(&mut s, speeds(0.1, 0.1), 100).unwrap();
    let e = s.encoders().unwrap();
    let (l, r) = s.bus.wheel_turns();
    assert!(l > 0.9 && r > 0.9, "both wheels turned forwards: {l} {r}");
    // One cycle of feedback latency at 100 mm/s is ~11 counts.
    assert!(
        (e.left as f64 - l * 1024.0).abs() < 15.0,
        "{e:?} vs {}",
        l * 1024.0
    );
    assert!(
        (e.right as f64 - r * 1024.0).abs() < 15.0,
        "{e:?} vs {}",
        r * 1024.0
    );
}

#[test]
fn halt_holds_the_drives_enabled_and_driving_resumes() {
    let mut s = up(json!({}));
    drive(&mut s, speeds(0.1, 0.1), 20).unwrap();
    s.stop().unwrap();
    assert_eq!(s.bus.sent(0x201).last().unwrap().data()[..2], [0x0F, 0x01]);
    s.bus.advance(Duration::from_millis(200));
    s.driver.poll().unwrap();
    for dev in 0..2 {
        assert_eq!(state(&s, dev), DriveState::OperationEnabled);
        assert_eq!(
            s.bus.with_device(dev, |d: &mut Cia402Device| d.velocity()),
            0.0
        );
    }
    assert_eq!(s.status(), DriveStatus::Stopped);
    drive(&mut s, speeds(0.1, 0.1), 20).unwrap();
    assert!(s.bus.with_device(0, |d: &mut Cia402Device| d.velocity()) > 500.0);
    assert_eq!(s.status(), DriveStatus::Ready);
}

#[test]
fn estop_is_a_quick_stop_and_later_commands_never_move_the_wheels() {
    let mut s = up(json!({}));
    drive(&mut s, speeds(0.1, 0.1), 20).unwrap();
    s.estop().unwrap();
    assert_eq!(
        u16::from_le_bytes(
            s.bus.sent(0x201).last().unwrap().data()[..2]
                .try_into()
                .unwrap()
        ),
        controlword::QUICK_STOP
    );
    drive(&mut s, speeds(0.1, 0.1), 10).unwrap();
    for dev in 0..2 {
        assert_eq!(state(&s, dev), DriveState::SwitchOnDisabled);
        assert_eq!(
            s.bus.with_device(dev, |d: &mut Cia402Device| d.velocity()),
            0.0
        );
    }
    // Velocity set-points are cleared while disabled.
    assert_eq!(
        &s.bus.sent(0x201).last().unwrap().data()[2..],
        &[0, 0, 0, 0]
    );
    assert_eq!(s.status(), DriveStatus::Stopped);
}

#[test]
fn command_timeout_on_the_drive_zeroes_velocity_and_is_reported() {
    let mut s = up(json!({}));
    drive(&mut s, speeds(0.1, 0.1), 20).unwrap();
    // The planner stalls: no command for 300 ms (deadline 250 ms), heartbeats still flow.
    s.bus.advance(Duration::from_millis(300));
    for dev in 0..2 {
        assert_eq!(
            s.bus.with_device(dev, |d: &mut Cia402Device| d.velocity()),
            0.0
        );
        assert_eq!(state(&s, dev), DriveState::Fault);
    }
    let e = drive(&mut s, speeds(0.1, 0.1), 1).unwrap_err();
    assert!(
        e.contains("emergency 0x8250") && e.contains("RPDO timeout"),
        "{e}"
    );
}

#[test]
fn the_drives_stop_by_themselves_when_the_host_heartbeat_stops() {
    // A long command deadline, so that the heartbeat consumer is what trips.
    let mut s = up(json!({"command_timeout_ms": 5000}));
    drive(&mut s, speeds(0.1, 0.1), 20).unwrap();
    s.bus.advance(Duration::from_millis(400));
    for dev in 0..2 {
        assert_eq!(state(&s, dev), DriveState::Fault);
        assert_eq!(
            s.bus.with_device(dev, |d: &mut Cia402Device| d.velocity()),
            0.0
        );
    }
    let e = drive(&mut s, speeds(0.1, 0.1), 1).unwrap_err();
    assert!(e.contains("0x8130") && e.contains("heartbeat"), "{e}");
}

#[test]
fn a_quiet_node_latches_a_fault_and_quick_stops_the_others() {
    let mut s = up(json!({}));
    drive(&mut s, speeds(0.1, 0.1), 20).unwrap();
    s.bus.with_device(1, |d: &mut Cia402Device| d.go_quiet());
    let e = drive(&mut s, speeds(0.1, 0.1), 30).unwrap_err();
    assert!(e.contains("node 2 (right) went quiet"), "{e}");
    let cw = s
        .bus
        .with_device(0, |d: &mut Cia402Device| *d.controlwords.last().unwrap());
    assert_eq!(cw, controlword::QUICK_STOP);
    s.bus.advance(Duration::from_millis(100));
    assert_eq!(
        s.bus.with_device(0, |d: &mut Cia402Device| d.velocity()),
        0.0
    );
    assert!(matches!(s.status(), DriveStatus::Fault(m) if m.contains("went quiet")));
}

#[test]
fn an_emergency_latches_until_an_explicit_reset() {
    let mut s = up(json!({}));
    drive(&mut s, speeds(0.1, 0.1), 5).unwrap();
    s.bus
        .with_device(0, |d: &mut Cia402Device| d.emergency(0x2310));
    let e = drive(&mut s, speeds(0.1, 0.1), 3).unwrap_err();
    assert!(
        e.contains("node 1 (left) emergency 0x2310 (continuous over-current)"),
        "{e}"
    );
    // Latched: driving and enabling are refused until reset.
    assert!(drive(&mut s, speeds(0.1, 0.1), 1).is_err());
    let again = s.enable().unwrap_err().to_string();
    assert!(again.contains("reset"), "{again}");
    s.reset().unwrap();
    s.enable().expect("enable after reset");
    let cws = s
        .bus
        .with_device(0, |d: &mut Cia402Device| d.controlwords.clone());
    assert!(cws.contains(&controlword::FAULT_RESET), "{cws:?}");
    assert_eq!(state(&s, 0), DriveState::OperationEnabled);
    // Enabled again at zero speed: the old set-point is gone.
    assert_eq!(
        &s.bus.sent(0x201).last().unwrap().data()[2..],
        &[0, 0, 0, 0]
    );
    drive(&mut s, speeds(0.1, 0.1), 10).unwrap();
}

#[test]
fn a_drive_left_in_fault_is_not_cleared_without_a_reset() {
    let mut s = Simulated::new(&config(json!({})), CRAWLER, None);
    s.bus.advance(Duration::from_millis(5));
    s.bus
        .with_device(1, |d: &mut Cia402Device| d.emergency(0x4210));
    let e = s.enable().unwrap_err().to_string();
    assert!(e.contains("emergency 0x4210") || e.contains("FAULT"), "{e}");
    s.reset().unwrap();
    s.enable().expect("reset clears it");
}

#[test]
fn an_sdo_abort_names_the_node_the_object_and_the_reason() {
    let mut s = Simulated::new(&config(json!({})), CRAWLER, None);
    s.bus.advance(Duration::from_millis(5));
    s.bus
        .with_device(1, |d: &mut Cia402Device| d.fail_sdo(0x6060, 0, 0x0609_0030));
    let e = s.enable().unwrap_err().to_string();
    assert!(
        e.contains("node 2 (right) refused SDO write of object 0x6060:00")
            && e.contains("0x06090030 (invalid value for parameter)"),
        "{e}"
    );
}

#[test]
fn a_node_rebooting_mid_run_is_a_fault() {
    let mut s = up(json!({}));
    drive(&mut s, speeds(0.1, 0.1), 5).unwrap();
    s.bus.with_device(0, |d: &mut Cia402Device| d.reboot());
    let e = drive(&mut s, speeds(0.1, 0.1), 3).unwrap_err();
    assert!(e.contains("node 1 (left) rebooted mid-run"), "{e}");
}

#[test]
fn bus_off_is_a_fault() {
    let mut s = up(json!({}));
    drive(&mut s, speeds(0.1, 0.1), 5).unwrap();
    s.bus.set_bus_off(true);
    let e = drive(&mut s, speeds(0.1, 0.1), 2).unwrap_err();
    assert!(e.contains("bus-off"), "{e}");
}

#[test]
fn a_full_transmit_queue_drops_frames_and_then_faults_without_retrying() {
    let mut s = up(json!({}));
    let before = s.bus.traffic().len();
    s.bus.set_tx_full(true);
    assert!(
        s.command(speeds(0.1, 0.1), 0.02).is_ok(),
        "one dropped cycle is tolerated"
    );
    let e = drive(&mut s, speeds(0.1, 0.1), 3).unwrap_err();
    assert!(e.contains("transmit failing"), "{e}");
    let host_after = s
        .bus
        .traffic()
        .iter()
        .skip(before)
        .filter(|t| t.from == planner_scorpion2_can::memory::Origin::Host)
        .count();
    assert_eq!(host_after, 0, "nothing was sent, and nothing retried");
}

#[test]
fn no_drive_on_the_bus_is_a_clear_bring_up_error() {
    let c = config(json!({"nodes": [
        {"node_id": 1, "side": "left"}, {"node_id": 2, "side": "right"}
    ]}));
    let bus = planner_scorpion2_can::MemoryBus::new(
        Duration::from_millis(1),
        Box::new(planner_scorpion2_can::memory::IdealWheels::new(0.03)),
    );
    let link = planner_scorpion2_can::cia402::link::Cia402::new(c.cia402.unwrap(), 0.03, 1024.0);
    let mut d = planner_scorpion2_can::Scorpion2::new(
        Box::new(bus.clone()),
        Box::new(bus.clock()),
        Box::new(link),
        1024.0,
    );
    let e = d.enable().unwrap_err().to_string();
    assert!(
        e.contains("node 1 (left), node 2 (right)") && e.contains("no boot-up message"),
        "{e}"
    );
}

#[test]
fn configuration_errors_name_the_field() {
    let bad = |v: serde_json::Value| Config::from_json(&v.to_string()).unwrap_err();
    let e = bad(
        json!({"profile": "cia402", "cia402": {"nodes": [{"node_id": 0, "side": "left"}, {"node_id": 2, "side": "right"}]}}),
    );
    assert!(e.contains("cia402.nodes[0].node_id: 0"), "{e}");
    let e =
        bad(json!({"profile": "cia402", "cia402": {"nodes": [{"node_id": 1, "side": "left"}]}}));
    assert!(e.contains("no node drives the right side"), "{e}");
    let e = bad(json!({"profile": "cia402"}));
    assert!(e.contains("needs a cia402 section"), "{e}");
    let e =
        bad(json!({"profile": "cia402", "cia402": {"nodes": [], "heartbeat_ms": 100}, "bogus": 1}));
    assert!(e.contains("bogus"), "{e}");
}
