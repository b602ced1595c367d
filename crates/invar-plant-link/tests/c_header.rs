//! The C header `include/invar_plant_link.h` against the Rust library, both ways: a C program
//! built with it writes a state that the library decodes, and reads a command the library
//! encoded (and refuses a corrupted one), value for value. It is also valid C++.

use invar_plant_link::{Command, CommandMode, MAX_JOINTS, MAX_MESSAGE, Message, carries};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command as Process, Stdio};

const PROBE: &str = r#"
#include <stdio.h>
#include "invar_plant_link.h"

int main(int argc, char **argv) {
  uint8_t buf[INVAR_LINK_MAX_MESSAGE];
  if (argc > 1 && strcmp(argv[1], "state") == 0) {
    size_t n = 3;
    uint16_t flags = INVAR_LINK_CARRIES_VELOCITY;
    size_t len = invar_link_put_header(buf, INVAR_LINK_STATE, (uint16_t)n, flags, 17, 0.0085,
                                       invar_link_state_values(n, flags));
    for (size_t i = 0; i < n; i++) {
      invar_link_put(buf, i, 0.5 + (double)i);
      invar_link_put(buf, n + i, -0.25 * (double)i);
    }
    fwrite(buf, 1, len, stdout);
    return 0;
  }
  size_t len = fread(buf, 1, sizeof buf, stdin);
  InvarLinkHeader h;
  int rc = invar_link_read_header(buf, len, &h);
  if (rc != 0) {
    printf("error %d\n", rc);
    return 0;
  }
  printf("kind %u seq %llu mode %u n %u time %.17g", (unsigned)h.kind, (unsigned long long)h.seq,
         (unsigned)h.flags, (unsigned)h.joints, h.time);
  unsigned count = h.joints + ((h.kind == INVAR_LINK_COMMAND && (h.flags & INVAR_LINK_TOOL_FORCE)) ? 3 : 0);
  for (unsigned i = 0; i < count; i++) printf(" %.17g", invar_link_get(buf, i));
  printf("\n");
  return 0;
}
"#;

fn include_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("include")
}

/// Compiles the probe; `None` (and a note) without a C compiler when INVAR_SKIP_C is set.
fn probe() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("link-c-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let src = dir.join("probe.c");
    std::fs::write(&src, PROBE).unwrap();
    let exe = dir.join("probe");
    let run = |compiler: &str, args: &[&str]| {
        Process::new(compiler)
            .args(["-Wall", "-Wextra", "-Werror"])
            .args(args)
            .arg(format!("-I{}", include_dir().display()))
            .arg(&src)
            .status()
    };
    match run("cc", &["-std=c11", "-o", exe.to_str().unwrap()]) {
        Ok(status) => assert!(status.success(), "the probe does not build with the header"),
        Err(e) if std::env::var_os("INVAR_SKIP_C").is_some() => {
            eprintln!("SKIPPED (INVAR_SKIP_C): no `cc` ({e})");
            return None;
        }
        Err(e) => panic!("no `cc` to build the probe ({e}): install a C compiler, or set INVAR_SKIP_C=1"),
    }
    let cpp = run("c++", &["-fsyntax-only", "-x", "c++"]).expect("a C++ compiler beside cc");
    assert!(cpp.success(), "the header does not compile as C++");
    Some(exe)
}

fn run_probe(exe: &Path, arg: Option<&str>, stdin: &[u8]) -> Vec<u8> {
    let mut child = Process::new(exe)
        .args(arg)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(stdin).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    out.stdout
}

#[test]
fn the_c_header_and_the_library_agree_both_ways() {
    let Some(exe) = probe() else { return };
    // C writes a state; Rust reads it.
    let bytes = run_probe(&exe, Some("state"), &[]);
    match Message::decode(&bytes).unwrap() {
        Message::State(s) => {
            assert_eq!((s.seq, s.time, s.joints), (17, 0.0085, 3));
            assert_eq!(&s.q[..3], &[0.5, 1.5, 2.5]);
            assert_eq!(&s.qd.unwrap()[..3], &[0.0, -0.25, -0.5]);
            assert!(s.effort.is_none() && s.force.is_none() && s.poses.is_none());
        }
        m => panic!("decoded {m:?}"),
    }
    // Rust writes a command; C reads it, every value to the last bit (%.17g round-trips).
    let mut values = [0.0; MAX_JOINTS];
    values[..4].copy_from_slice(&[1.25, -3.0e-7, 12.0, std::f64::consts::PI]);
    let cmd = Message::Command(Command {
        seq: 123_456_789_012,
        time: 61.7305,
        mode: CommandMode::Velocity,
        joints: 4,
        values,
        tool_force: None,
    });
    let mut buf = [0u8; MAX_MESSAGE];
    let n = cmd.encode(&mut buf).unwrap();
    let text = String::from_utf8(run_probe(&exe, None, &buf[..n])).unwrap();
    let fields: Vec<&str> = text.split_whitespace().collect();
    assert_eq!(
        &fields[..9],
        &["kind", "4", "seq", "123456789012", "mode", "2", "n", "4", "time"],
        "{text}"
    );
    assert_eq!(fields[9].parse::<f64>().unwrap(), 61.7305, "{text}");
    let got: Vec<f64> = fields[10..].iter().map(|v| v.parse().unwrap()).collect();
    assert_eq!(got, values[..4].to_vec(), "{text}");
    // With a force on the tool: the flag above the mode, three values after the joints'.
    let forced = Message::Command(Command {
        seq: 5,
        time: 0.0025,
        mode: CommandMode::Torque,
        joints: 2,
        values,
        tool_force: Some([1.5, -2.0, 0.25]),
    });
    let m = forced.encode(&mut buf).unwrap();
    assert_eq!(m, 32 + 8 * 5);
    let text = String::from_utf8(run_probe(&exe, None, &buf[..m])).unwrap();
    let fields: Vec<&str> = text.split_whitespace().collect();
    assert_eq!(&fields[4..8], &["mode", "256", "n", "2"], "{text}");
    let got: Vec<f64> = fields[10..].iter().map(|v| v.parse().unwrap()).collect();
    assert_eq!(got, [values[0], values[1], 1.5, -2.0, 0.25], "{text}");
    let n = cmd.encode(&mut buf).unwrap();
    // Corrupted: another version, a length that does not match the joints, unknown state flags.
    let mut bad = buf[..n].to_vec();
    bad[4] = 2;
    assert_eq!(String::from_utf8(run_probe(&exe, None, &bad)).unwrap(), "error -3\n");
    let text = String::from_utf8(run_probe(&exe, None, &buf[..n - 8])).unwrap();
    assert_eq!(text, "error -7\n");
    let state = invar_plant_link::State {
        seq: 0,
        time: 0.0,
        joints: 1,
        q: [0.0; MAX_JOINTS],
        qd: None,
        effort: None,
        force: Some([0.0; 3]),
        poses: None,
    };
    let n = Message::State(state).encode(&mut buf).unwrap();
    assert_eq!(u16::from_le_bytes([buf[14], buf[15]]), carries::FORCE);
    buf[14] = 0x30;
    assert_eq!(
        String::from_utf8(run_probe(&exe, None, &buf[..n])).unwrap(),
        "error -6\n"
    );
}
