//! The protocol's layout against bytes written by hand from `docs/external-plant.md`, every
//! message through encode and decode, every refusal, and a session over each transport.

use invar_plant_link::{
    Command, CommandMode, Endpoint, EndpointAddress, HEADER_BYTES, Hello, Kind, LinkError, MAX_JOINTS, MAX_MESSAGE,
    Message, State, TransportError, Welcome, carries,
};
use std::time::Duration;

fn state(joints: usize, flags: u16) -> State {
    let v = |k: f64| std::array::from_fn(|i| k + i as f64 * 0.25);
    State {
        seq: 42,
        time: 0.021,
        joints,
        q: v(1.0),
        qd: (flags & carries::VELOCITY != 0).then(|| v(-2.0)),
        effort: (flags & carries::EFFORT != 0).then(|| v(3.0)),
        force: (flags & carries::FORCE != 0).then_some([0.5, -0.5, 9.0]),
        poses: (flags & carries::POSES != 0).then(|| std::array::from_fn(|b| [b as f64, 0.1, 0.2, 1.0, 0.0, 0.0, 0.0])),
    }
}

/// A decoded state equals the sent one in the entries in use (the rest is zero on decode).
fn same_state(a: &State, b: &State) -> bool {
    let n = a.joints;
    let used = |x: &Option<[f64; MAX_JOINTS]>| x.map(|v| v[..n].to_vec());
    a.seq == b.seq
        && a.time == b.time
        && n == b.joints
        && a.q[..n] == b.q[..n]
        && used(&a.qd) == used(&b.qd)
        && used(&a.effort) == used(&b.effort)
        && a.force == b.force
        && a.poses.map(|p| p[..=n].to_vec()) == b.poses.map(|p| p[..=n].to_vec())
}

#[test]
fn every_state_layout_round_trips_at_every_joint_count() {
    let mut buf = [0u8; MAX_MESSAGE];
    for joints in 0..=MAX_JOINTS {
        for flags in 0..=carries::ALL {
            let s = state(joints, flags);
            let n = Message::State(s).encode(&mut buf).unwrap();
            let mut values = joints;
            values += if flags & carries::VELOCITY != 0 { joints } else { 0 };
            values += if flags & carries::EFFORT != 0 { joints } else { 0 };
            values += if flags & carries::FORCE != 0 { 3 } else { 0 };
            values += if flags & carries::POSES != 0 {
                7 * (joints + 1)
            } else {
                0
            };
            assert_eq!(n, HEADER_BYTES + 8 * values, "{joints} joints, flags {flags}");
            assert_eq!(u16::from_le_bytes([buf[14], buf[15]]), flags);
            match Message::decode(&buf[..n]).unwrap() {
                Message::State(d) => assert!(same_state(&s, &d), "{joints} joints, flags {flags}"),
                m => panic!("decoded {m:?}"),
            }
        }
    }
    // The largest message fits the buffer every endpoint keeps.
    assert_eq!(
        Message::State(state(MAX_JOINTS, carries::ALL))
            .encode(&mut buf)
            .unwrap(),
        MAX_MESSAGE
    );
}

#[test]
fn the_other_kinds_round_trip() {
    let mut buf = [0u8; MAX_MESSAGE];
    let mut values = [0.0; MAX_JOINTS];
    values[..7].copy_from_slice(&[1.0, -2.0, 3.5, 0.0, -0.0, 1e-300, 87.0]);
    for m in [
        Message::Hello(Hello {
            joints: 7,
            dt: 5e-4,
            mode: CommandMode::Torque,
            tool_force: false,
        }),
        Message::Hello(Hello {
            joints: 6,
            dt: 1e-3,
            mode: CommandMode::Velocity,
            tool_force: false,
        }),
        Message::Welcome(Welcome {
            joints: 7,
            dt: 5e-4,
            carries: carries::VELOCITY | carries::POSES,
        }),
        Message::Command(Command {
            seq: u64::MAX,
            time: 12.5,
            mode: CommandMode::Position,
            joints: 7,
            values,
            tool_force: None,
        }),
        Message::Bye { seq: 30_000 },
    ] {
        let n = m.encode(&mut buf).unwrap();
        assert_eq!(Message::decode(&buf[..n]).unwrap(), m, "{:?}", m.kind());
    }
}

/// A torque command for two joints, written byte by byte from the layout in the docs.
#[test]
fn a_command_is_the_documented_bytes() {
    let mut want = Vec::new();
    want.extend_from_slice(b"INVL");
    want.extend_from_slice(&1u16.to_le_bytes()); // version
    want.extend_from_slice(&4u16.to_le_bytes()); // kind: command
    want.extend_from_slice(&48u32.to_le_bytes()); // length: 32 + 2 × 8
    want.extend_from_slice(&2u16.to_le_bytes()); // joints
    want.extend_from_slice(&0u16.to_le_bytes()); // mode: torque
    want.extend_from_slice(&9u64.to_le_bytes()); // seq
    want.extend_from_slice(&0.0045f64.to_le_bytes()); // time
    want.extend_from_slice(&1.5f64.to_le_bytes());
    want.extend_from_slice(&(-0.25f64).to_le_bytes());
    let mut values = [0.0; MAX_JOINTS];
    values[..2].copy_from_slice(&[1.5, -0.25]);
    let m = Message::Command(Command {
        seq: 9,
        time: 0.0045,
        mode: CommandMode::Torque,
        joints: 2,
        values,
        tool_force: None,
    });
    let mut buf = [0u8; MAX_MESSAGE];
    let n = m.encode(&mut buf).unwrap();
    assert_eq!(&buf[..n], &want[..]);
    assert_eq!(Message::decode(&want).unwrap(), m);
}

#[test]
fn bad_bytes_are_refused_with_why() {
    let mut buf = [0u8; MAX_MESSAGE];
    let n = Message::State(state(3, carries::VELOCITY)).encode(&mut buf).unwrap();
    let good = buf[..n].to_vec();
    let with = |at: usize, bytes: &[u8]| {
        let mut b = good.clone();
        b[at..at + bytes.len()].copy_from_slice(bytes);
        Message::decode(&b).unwrap_err()
    };
    assert_eq!(
        Message::decode(&good[..10]).unwrap_err(),
        LinkError::Short { got: 10, need: 32 }
    );
    assert!(matches!(with(0, b"RTDE"), LinkError::Magic(m) if &m == b"RTDE"));
    assert_eq!(with(4, &2u16.to_le_bytes()), LinkError::Version { found: 2 });
    assert_eq!(with(6, &9u16.to_le_bytes()), LinkError::Kind(9));
    assert_eq!(with(12, &17u16.to_le_bytes()), LinkError::Joints(17));
    assert_eq!(with(14, &0x10u16.to_le_bytes()), LinkError::Flags(0x10));
    // The header says one thing, the datagram another.
    let e = Message::decode(&good[..n - 8]).unwrap_err();
    assert!(
        matches!(
            e,
            LinkError::Length {
                kind: Kind::State,
                joints: 3,
                expected: 80,
                said: 80,
                got: 72
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("is 80 bytes"), "{e}");
    // Claiming velocities without sending them.
    assert!(matches!(
        with(14, &(carries::VELOCITY | carries::EFFORT).to_le_bytes()),
        LinkError::Length { .. }
    ));
    // A NaN joint position, a NaN time.
    let e = with(HEADER_BYTES + 8, &f64::NAN.to_le_bytes());
    assert!(matches!(e, LinkError::NotFinite { field: "q", .. }), "{e:?}");
    assert!(matches!(
        with(24, &f64::INFINITY.to_le_bytes()),
        LinkError::NotFinite { field: "time", .. }
    ));
    // A command of an unknown mode.
    let c = Message::Command(Command {
        seq: 0,
        time: 0.0,
        mode: CommandMode::Torque,
        joints: 1,
        values: [0.0; MAX_JOINTS],
        tool_force: None,
    });
    let n = c.encode(&mut buf).unwrap();
    buf[14..16].copy_from_slice(&7u16.to_le_bytes());
    assert_eq!(Message::decode(&buf[..n]).unwrap_err(), LinkError::Mode(7));
    // Encoding: too many joints, too small a buffer.
    let mut s = state(3, 0);
    s.joints = MAX_JOINTS + 1;
    assert_eq!(
        Message::State(s).encode(&mut buf).unwrap_err(),
        LinkError::Joints(MAX_JOINTS + 1)
    );
    assert_eq!(
        c.encode(&mut buf[..20]).unwrap_err(),
        LinkError::Buffer { got: 20, need: 40 }
    );
}

#[test]
fn addresses_parse_or_say_what_is_expected() {
    assert_eq!(
        "unix:/tmp/p.sock".parse::<EndpointAddress>().unwrap(),
        EndpointAddress::Unix("/tmp/p.sock".into())
    );
    assert_eq!(
        "udp:127.0.0.1:9870".parse::<EndpointAddress>().unwrap(),
        EndpointAddress::Udp("127.0.0.1:9870".parse().unwrap())
    );
    for (bad, why) in [
        ("tcp:1.2.3.4:5", "`unix:PATH` or `udp:HOST:PORT` expected"),
        ("unix:", "a path is needed"),
        ("udp:localhost:9870", "numeric host"),
    ] {
        let e = bad.parse::<EndpointAddress>().unwrap_err().to_string();
        assert!(e.contains(bad) && e.contains(why), "{e}");
    }
}

/// Hello, welcome, a few states and commands, and bye, between a bound and a connected
/// endpoint.
fn session(plant_at: &EndpointAddress) {
    let mut plant = Endpoint::bind(plant_at).unwrap();
    let bound: EndpointAddress = plant.address().parse().unwrap();
    let mut host = Endpoint::connect(&bound).unwrap();
    // The plant cannot answer before anyone wrote to it.
    assert!(matches!(
        plant.send(&Message::Bye { seq: 0 }),
        Err(TransportError::NoPeer(_))
    ));
    let hello = Message::Hello(Hello {
        joints: 3,
        dt: 5e-4,
        mode: CommandMode::Torque,
        tool_force: false,
    });
    host.send(&hello).unwrap();
    let wait = Some(Duration::from_secs(5));
    assert_eq!(plant.recv(wait).unwrap(), Some(hello));
    let welcome = Message::Welcome(Welcome {
        joints: 3,
        dt: 5e-4,
        carries: carries::VELOCITY,
    });
    plant.send(&welcome).unwrap();
    assert_eq!(host.recv(wait).unwrap(), Some(welcome));
    for seq in 0..5u64 {
        let mut s = state(3, carries::VELOCITY);
        s.seq = seq;
        plant.send(&Message::State(s)).unwrap();
        let Some(Message::State(got)) = host.recv(wait).unwrap() else {
            panic!("no state {seq}")
        };
        assert!(same_state(&s, &got));
        let mut values = [0.0; MAX_JOINTS];
        values[0] = seq as f64;
        let c = Message::Command(Command {
            seq,
            time: got.time,
            mode: CommandMode::Torque,
            joints: 3,
            values,
            tool_force: None,
        });
        host.send(&c).unwrap();
        assert_eq!(plant.recv(wait).unwrap(), Some(c));
    }
    // Nothing more: a short wait returns empty-handed.
    assert_eq!(host.recv(Some(Duration::from_millis(20))).unwrap(), None);
    host.send(&Message::Bye { seq: 4 }).unwrap();
    assert_eq!(plant.recv(wait).unwrap(), Some(Message::Bye { seq: 4 }));
}

#[test]
fn a_session_over_a_unix_socket() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("link-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    session(&EndpointAddress::Unix(dir.join("plant.sock")));
}

#[test]
fn a_session_over_udp_on_loopback() {
    session(&"udp:127.0.0.1:0".parse().unwrap());
}

#[test]
fn a_command_with_a_force_on_the_tool_carries_it_after_the_joints() {
    let mut values = [0.0; MAX_JOINTS];
    values[..3].copy_from_slice(&[0.5, -1.0, 2.0]);
    let c = Message::Command(Command {
        seq: 11,
        time: 0.0055,
        mode: CommandMode::Torque,
        joints: 3,
        values,
        tool_force: Some([3.0, -4.5, 0.125]),
    });
    let mut buf = [0u8; MAX_MESSAGE];
    let n = c.encode(&mut buf).unwrap();
    // The flag (bit 8) above the mode, three more values: 32 + 8 · (3 + 3) bytes.
    assert_eq!(n, 80);
    assert_eq!(u16::from_le_bytes([buf[14], buf[15]]), 0x0100);
    assert_eq!(f64::from_le_bytes(buf[56..64].try_into().unwrap()), 3.0);
    assert_eq!(f64::from_le_bytes(buf[72..80].try_into().unwrap()), 0.125);
    assert_eq!(Message::decode(&buf[..n]).unwrap(), c);
    // A Hello says the commands will carry it.
    let h = Message::Hello(Hello {
        joints: 3,
        dt: 5e-4,
        mode: CommandMode::Velocity,
        tool_force: true,
    });
    let k = h.encode(&mut buf).unwrap();
    assert_eq!(u16::from_le_bytes([buf[14], buf[15]]), 0x0102);
    assert_eq!(Message::decode(&buf[..k]).unwrap(), h);
    // Without the three values the length is wrong; an undefined bit is refused.
    let n = c.encode(&mut buf).unwrap();
    buf[8..12].copy_from_slice(&56u32.to_le_bytes());
    assert!(matches!(
        Message::decode(&buf[..56]),
        Err(LinkError::Length { expected: 80, .. })
    ));
    let n2 = c.encode(&mut buf).unwrap();
    assert_eq!(n, n2);
    buf[15] |= 0x02;
    assert!(matches!(Message::decode(&buf[..n]), Err(LinkError::Mode(0x0300))));
}
