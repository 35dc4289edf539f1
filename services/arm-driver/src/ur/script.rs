//! The URScript servo program the driver runs on the UR controller, and its uploader.
//!
//! The program talks to the driver through the RTDE registers of the register layout
//! ([`registers`](crate::ur::registers)): the driver writes a [`ScriptMode`], a command counter
//! and the target pose every cycle ([`ServoRegisters`](crate::ur::rtde::ServoRegisters)); the
//! program writes back a [`ScriptState`] and the last counter it consumed
//! ([`RobotState`](crate::ur::rtde::RobotState)).
//!
//! The program ([`servo_script`]), exactly (the test emulator implements the same):
//!
//! 1. At start: `rtde_set_watchdog("input_int_register_{o+1}", rtde_watchdog_min_hz, "stop")`
//!    (the controller stops the program if the driver's input packages stop arriving), state
//!    [`ScriptState::Idle`], `last_counter` = the current counter, `stale` = 0, not tripped,
//!    not moving.
//! 2. Every controller cycle: read mode and counter. A counter different from `last_counter`
//!    sets `stale` = 0 and `last_counter` = counter; an unchanged one increments `stale`.
//!    Write `last_counter` to `output_int_register_{o+1}`. Then by mode (see [`ScriptMode`]):
//!    - Servo, tripped: nothing (`sync()`), state stays Tripped.
//!    - Servo, `stale >= watchdog_cycles`: `stopl(stop_deceleration_m_s2)`, tripped, state
//!      [`ScriptState::Tripped`].
//!    - Servo otherwise: state [`ScriptState::Servoing`], then
//!      `servoj(get_inverse_kin(p[target]), t=servo_period_s, lookahead_time=lookahead_time_s,
//!      gain=gain)`, which blocks one period.
//!    - Exit: `stopl(stop_deceleration_m_s2)`, state [`ScriptState::NotRunning`], the program
//!      ends.
//!    - Idle, Stop or any other code: the trip is cleared; `stopl` if it was moving, else
//!      `sync()`; state [`ScriptState::Idle`] for Idle, [`ScriptState::Stopped`] otherwise.
//!
//! Consequences for the driver: switch to Servo in the same package that advances the counter
//! (a counter left unchanged for `watchdog_cycles` cycles before trips on the first Servo
//! cycle); after a trip, go through Idle or Stop to servo again. A program stopped from
//! outside (the RTDE watchdog, PolyScope, a protective stop) writes nothing more: the output
//! registers keep their last values, so read `runtime_state` (2 = PLAYING) too.

use std::io::{ErrorKind, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

use thiserror::Error;

use crate::ur::registers::{ScriptMode, ScriptState, check_register_offset};

/// The program's name: the text begins with `def sg_servo():` and ends with `end\n`.
pub const SCRIPT_NAME: &str = "sg_servo";
/// The controller's secondary client interface, which runs a program sent to it as text.
pub const SECONDARY_PORT: u16 = 30002;

/// What the program is generated with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScriptParams {
    /// First register (see [`registers`](crate::ur::registers); 24..=42).
    pub register_offset: u8,
    /// `servoj` time `t`: one controller cycle (s, 0.002 on e-Series; 0.002..=0.5).
    pub servo_period_s: f64,
    /// `servoj` lookahead time (s, 0.03..=0.2).
    pub lookahead_time_s: f64,
    /// `servoj` proportional gain (100..=2000).
    pub gain: f64,
    /// Tool deceleration of every `stopl` (m/s², > 0).
    pub stop_deceleration_m_s2: f64,
    /// Servo cycles with an unchanged counter before the program trips (≥ 1).
    pub watchdog_cycles: u32,
    /// The controller's RTDE watchdog on `input_int_register_{o+1}`: input packages slower
    /// than this stop the program (Hz, > 0).
    pub rtde_watchdog_min_hz: f64,
}

impl Default for ScriptParams {
    /// The `[ur_rtde]` defaults: offset 24, 2 ms, lookahead 0.1 s, gain 600, 10 m/s², 10
    /// cycles (20 ms), 10 Hz.
    fn default() -> Self {
        Self {
            register_offset: 24,
            servo_period_s: 0.002,
            lookahead_time_s: 0.1,
            gain: 600.0,
            stop_deceleration_m_s2: 10.0,
            watchdog_cycles: 10,
            rtde_watchdog_min_hz: 10.0,
        }
    }
}

fn check_range(what: &str, value: f64, lo: f64, hi: f64) -> Result<(), String> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(format!("{what} is {value}, must be in {lo}..={hi}"))
    }
}

fn check_positive(what: &str, value: f64) -> Result<(), String> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(format!("{what} is {value}, must be finite and > 0"))
    }
}

impl ScriptParams {
    /// Checks every field against the ranges on its doc (the controller's `servoj` ranges for
    /// lookahead and gain).
    pub fn validate(&self) -> Result<(), String> {
        check_register_offset(self.register_offset)?;
        check_range("servo_period_s", self.servo_period_s, 0.002, 0.5)?;
        check_range("lookahead_time_s", self.lookahead_time_s, 0.03, 0.2)?;
        check_range("gain", self.gain, 100.0, 2000.0)?;
        check_positive("stop_deceleration_m_s2", self.stop_deceleration_m_s2)?;
        check_positive("rtde_watchdog_min_hz", self.rtde_watchdog_min_hz)?;
        if self.watchdog_cycles == 0 {
            return Err("watchdog_cycles is 0, must be at least 1".to_owned());
        }
        Ok(())
    }
}

/// A float as URScript source: Rust's shortest round-trip form (never an exponent), with a
/// decimal point.
fn float_literal(x: f64) -> String {
    let s = format!("{x}");
    if s.contains('.') || !x.is_finite() {
        s
    } else {
        format!("{s}.0")
    }
}

/// The URScript program text for `params` (see the module docs for what it does). Call
/// [`ScriptParams::validate`] first: the text is written with whatever it is given.
#[must_use]
pub fn servo_script(params: &ScriptParams) -> String {
    let o = u16::from(params.register_offset);
    let (mode_reg, counter_reg) = (o, o + 1);
    let period = float_literal(params.servo_period_s);
    let lookahead = float_literal(params.lookahead_time_s);
    let gain = float_literal(params.gain);
    let decel = float_literal(params.stop_deceleration_m_s2);
    let watchdog_hz = float_literal(params.rtde_watchdog_min_hz);
    let cycles = params.watchdog_cycles;
    let target = (0..6)
        .map(|k| format!("read_input_float_register({})", o + k))
        .collect::<Vec<_>>()
        .join(", ");
    let (idle, servoing, stopped, tripped, not_running) = (
        ScriptState::Idle.code(),
        ScriptState::Servoing.code(),
        ScriptState::Stopped.code(),
        ScriptState::Tripped.code(),
        ScriptState::NotRunning.code(),
    );
    let (m_idle, m_servo, m_exit) = (
        ScriptMode::Idle.code(),
        ScriptMode::Servo.code(),
        ScriptMode::Exit.code(),
    );
    // The header names `ur_script.rs`, this module's file before the driver's folders were
    // reorganised: kept so that the uploaded program's bytes did not change with the move.
    format!(
        "def {SCRIPT_NAME}():
  # shared-grasp servo program, generated by sg-arm-driver (ur_script.rs).
  # In:  input_int_register_{mode_reg} mode (0 idle, 1 servo, 2 stop, 3 exit),
  #      input_int_register_{counter_reg} command counter (+1 per new set-point),
  #      input_double_register_{o}..{last} target TCP pose, base frame.
  # Out: output_int_register_{mode_reg} state (0 not running, 1 idle, 2 servoing, 3 stopped, 4 tripped),
  #      output_int_register_{counter_reg} last counter consumed.
  REGISTER_OFFSET = {o}
  SERVO_PERIOD = {period}
  LOOKAHEAD_TIME = {lookahead}
  GAIN = {gain}
  STOP_DECELERATION = {decel}
  WATCHDOG_CYCLES = {cycles}
  rtde_set_watchdog(\"input_int_register_{counter_reg}\", {watchdog_hz}, \"stop\")
  write_output_integer_register({mode_reg}, {idle})
  last_counter = read_input_integer_register({counter_reg})
  write_output_integer_register({counter_reg}, last_counter)
  stale = 0
  tripped = False
  moving = False
  running = True
  while running:
    mode = read_input_integer_register({mode_reg})
    counter = read_input_integer_register({counter_reg})
    if counter != last_counter:
      stale = 0
      last_counter = counter
    else:
      stale = stale + 1
    end
    write_output_integer_register({counter_reg}, last_counter)
    if mode == {m_servo}:
      if tripped:
        sync()
      elif stale >= WATCHDOG_CYCLES:
        stopl(STOP_DECELERATION)
        moving = False
        tripped = True
        write_output_integer_register({mode_reg}, {tripped})
      else:
        target = p[{target}]
        write_output_integer_register({mode_reg}, {servoing})
        moving = True
        servoj(get_inverse_kin(target), t=SERVO_PERIOD, lookahead_time=LOOKAHEAD_TIME, gain=GAIN)
      end
    elif mode == {m_exit}:
      stopl(STOP_DECELERATION)
      moving = False
      write_output_integer_register({mode_reg}, {not_running})
      running = False
    else:
      tripped = False
      if moving:
        stopl(STOP_DECELERATION)
        moving = False
      else:
        sync()
      end
      if mode == {m_idle}:
        write_output_integer_register({mode_reg}, {idle})
      else:
        write_output_integer_register({mode_reg}, {stopped})
      end
    end
  end
end
",
        last = o + 5,
    )
}

/// Why a program could not be sent.
#[derive(Debug, Error)]
pub enum ScriptUploadError {
    /// `address:port` does not resolve.
    #[error("cannot resolve UR controller address {address}:{port}")]
    Resolve {
        /// The address given.
        address: String,
        /// The port given.
        port: u16,
    },
    /// No resolved address accepted a connection in time.
    #[error(
        "cannot connect to the UR controller's script port {address}:{port} (is the robot on and \
         in remote control?): {source}"
    )]
    Connect {
        /// The address given.
        address: String,
        /// The port given.
        port: u16,
        /// The last connect error.
        #[source]
        source: std::io::Error,
    },
    /// Writing the program failed.
    #[error("sending the URScript program to {address}:{port}: {source}")]
    Write {
        /// The address given.
        address: String,
        /// The port given.
        port: u16,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
}

/// Sends `script` to the controller's script port (normally [`SECONDARY_PORT`]), which runs it
/// as a program (replacing a running one): TCP connect (each resolved address up to `timeout`),
/// write with a `timeout` write timeout, flush, half-close, then read and discard until the
/// controller closes or `timeout` (at most 0.5 s) passes, so that closing cannot reset the
/// connection before the program is sent.
pub fn upload_script(
    address: &str,
    port: u16,
    script: &str,
    timeout: Duration,
) -> Result<(), ScriptUploadError> {
    let resolve_error = || ScriptUploadError::Resolve {
        address: address.to_owned(),
        port,
    };
    let addrs: Vec<_> = (address, port)
        .to_socket_addrs()
        .map_err(|_| resolve_error())?
        .collect();
    let timeout = timeout.max(Duration::from_millis(1));
    let mut last_error = None;
    let mut stream = None;
    for addr in &addrs {
        match TcpStream::connect_timeout(addr, timeout) {
            Ok(s) => {
                stream = Some(s);
                break;
            }
            Err(e) => last_error = Some(e),
        }
    }
    let Some(mut stream) = stream else {
        return Err(match last_error {
            Some(source) => ScriptUploadError::Connect {
                address: address.to_owned(),
                port,
                source,
            },
            None => resolve_error(),
        });
    };
    let write_error = |source| ScriptUploadError::Write {
        address: address.to_owned(),
        port,
        source,
    };
    stream
        .set_write_timeout(Some(timeout))
        .map_err(write_error)?;
    stream.write_all(script.as_bytes()).map_err(write_error)?;
    stream.flush().map_err(write_error)?;
    stream
        .shutdown(std::net::Shutdown::Write)
        .map_err(write_error)?;
    // Drain what the controller streams on this port (robot state) until it closes.
    let linger_end = Instant::now() + timeout.min(Duration::from_millis(500));
    let mut sink = [0u8; 4096];
    loop {
        let left = linger_end.saturating_duration_since(Instant::now());
        if left.is_zero() || stream.set_read_timeout(Some(left)).is_err() {
            break;
        }
        match stream.read(&mut sink) {
            Ok(0) => break,
            Ok(_) => {}
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(_) => break,
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_validate() {
        assert_eq!(ScriptParams::default().validate(), Ok(()));
        let bad = [
            ScriptParams {
                register_offset: 43,
                ..ScriptParams::default()
            },
            ScriptParams {
                lookahead_time_s: 0.01,
                ..ScriptParams::default()
            },
            ScriptParams {
                gain: 3000.0,
                ..ScriptParams::default()
            },
            ScriptParams {
                gain: f64::NAN,
                ..ScriptParams::default()
            },
            ScriptParams {
                servo_period_s: 0.0,
                ..ScriptParams::default()
            },
            ScriptParams {
                stop_deceleration_m_s2: -1.0,
                ..ScriptParams::default()
            },
            ScriptParams {
                watchdog_cycles: 0,
                ..ScriptParams::default()
            },
            ScriptParams {
                rtde_watchdog_min_hz: f64::INFINITY,
                ..ScriptParams::default()
            },
        ];
        for p in bad {
            assert!(p.validate().is_err(), "{p:?}");
        }
    }

    #[test]
    fn float_literals_have_a_point_and_no_exponent() {
        assert_eq!(float_literal(600.0), "600.0");
        assert_eq!(float_literal(0.1), "0.1");
        assert_eq!(float_literal(0.002), "0.002");
        assert_eq!(float_literal(1e-7), "0.0000001");
        assert_eq!(float_literal(-2.5), "-2.5");
    }

    #[test]
    fn script_text_uses_the_configured_registers_and_values() {
        let params = ScriptParams {
            register_offset: 30,
            servo_period_s: 0.002,
            lookahead_time_s: 0.05,
            gain: 1200.0,
            stop_deceleration_m_s2: 4.5,
            watchdog_cycles: 7,
            rtde_watchdog_min_hz: 20.0,
        };
        let text = servo_script(&params);
        assert!(text.starts_with("def sg_servo():\n"));
        assert!(text.ends_with("\nend\n"));
        for needle in [
            "rtde_set_watchdog(\"input_int_register_31\", 20.0, \"stop\")",
            "mode = read_input_integer_register(30)",
            "counter = read_input_integer_register(31)",
            "write_output_integer_register(31, last_counter)",
            "write_output_integer_register(30, 4)",
            "read_input_float_register(30), read_input_float_register(31), \
             read_input_float_register(32), read_input_float_register(33), \
             read_input_float_register(34), read_input_float_register(35)]",
            "LOOKAHEAD_TIME = 0.05",
            "GAIN = 1200.0",
            "STOP_DECELERATION = 4.5",
            "WATCHDOG_CYCLES = 7",
            "SERVO_PERIOD = 0.002",
            "servoj(get_inverse_kin(target), t=SERVO_PERIOD, lookahead_time=LOOKAHEAD_TIME, gain=GAIN)",
        ] {
            assert!(text.contains(needle), "missing {needle:?} in\n{text}");
        }
        // Every register call stays within the offset's registers.
        for line in text.lines().filter(|l| l.contains("_register(")) {
            for call in line.split("_register(").skip(1) {
                let number: String = call.chars().take_while(char::is_ascii_digit).collect();
                if let Ok(n) = number.parse::<u16>() {
                    assert!((30..=35).contains(&n), "register {n} in {line:?}");
                }
            }
        }
        // Blocks are balanced: one `end` per `def`, `while`, `if`.
        let opens = text
            .lines()
            .map(str::trim_start)
            .filter(|l| l.starts_with("def ") || l.starts_with("while ") || l.starts_with("if "))
            .count();
        let ends = text.lines().filter(|l| l.trim() == "end").count();
        assert_eq!(opens, ends, "{text}");
    }

    #[test]
    fn upload_to_a_closed_port_is_a_connect_error() {
        let port = {
            let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
            l.local_addr().expect("addr").port()
        };
        let err = upload_script("127.0.0.1", port, "def x():\nend\n", Duration::from_secs(1))
            .expect_err("nothing listens");
        assert!(matches!(err, ScriptUploadError::Connect { .. }), "{err}");
        assert!(
            err.to_string().contains(&format!("127.0.0.1:{port}")),
            "{err}"
        );
    }
}
