//! The ATI Net F/T Raw Data Transfer (RDT) wire format (RUNTIME.md §B.6): an 8-byte request
//! and a 36-byte response record, both big-endian, over UDP port [`RDT_PORT`].

use thiserror::Error;

/// The UDP port the Net F/T box listens on for RDT requests.
pub const RDT_PORT: u16 = 49152;
/// First field of every request.
pub const RDT_HEADER: u16 = 0x1234;
/// Length of a request datagram, bytes.
pub const REQUEST_LEN: usize = 8;
/// Length of a response record, bytes.
pub const RECORD_LEN: usize = 36;

/// An RDT command code (`u16` at bytes 2–3 of a request).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RdtCommand {
    /// `0x0000`: stop streaming.
    Stop,
    /// `0x0002`: start high-speed real-time streaming of `sample_count` records.
    StartHighSpeed,
    /// `0x0041`: reset the threshold latch.
    ResetThresholdLatch,
    /// `0x0042`: set the software bias on the box (zero the current reading).
    SetSoftwareBias,
}

impl RdtCommand {
    /// The command's wire code.
    #[must_use]
    pub fn code(self) -> u16 {
        match self {
            Self::Stop => 0x0000,
            Self::StartHighSpeed => 0x0002,
            Self::ResetThresholdLatch => 0x0041,
            Self::SetSoftwareBias => 0x0042,
        }
    }

    /// The command of a wire code, `None` if unknown.
    #[must_use]
    pub fn from_code(code: u16) -> Option<Self> {
        match code {
            0x0000 => Some(Self::Stop),
            0x0002 => Some(Self::StartHighSpeed),
            0x0041 => Some(Self::ResetThresholdLatch),
            0x0042 => Some(Self::SetSoftwareBias),
            _ => None,
        }
    }
}

/// Why a datagram is not a valid RDT request or record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum RdtError {
    /// The datagram has the wrong length.
    #[error("RDT datagram is {got} bytes, expected {expected}")]
    WrongLength {
        /// The length the layout needs.
        expected: usize,
        /// The length received.
        got: usize,
    },
    /// The request header is not `0x1234`.
    #[error("RDT request header is {0:#06x}, expected 0x1234")]
    WrongHeader(u16),
    /// The request command code is not one of [`RdtCommand`].
    #[error("unknown RDT command {0:#06x}")]
    UnknownCommand(u16),
}

/// A request: `u16 header = 0x1234, u16 command, u32 sample_count`, big-endian.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RdtRequest {
    /// What to do.
    pub command: RdtCommand,
    /// Records to stream for [`RdtCommand::StartHighSpeed`]; 0 means infinite.
    pub sample_count: u32,
}

impl RdtRequest {
    /// Start infinite high-speed streaming (`sample_count = 0`).
    #[must_use]
    pub fn start_streaming() -> Self {
        Self {
            command: RdtCommand::StartHighSpeed,
            sample_count: 0,
        }
    }

    /// Stop streaming.
    #[must_use]
    pub fn stop() -> Self {
        Self {
            command: RdtCommand::Stop,
            sample_count: 0,
        }
    }

    /// Set the box's software bias.
    #[must_use]
    pub fn set_bias() -> Self {
        Self {
            command: RdtCommand::SetSoftwareBias,
            sample_count: 0,
        }
    }

    /// The 8 wire bytes. `sample_count` is written as a full big-endian `u32` in bytes 4–7
    /// (the authors' `pack()` wrote its low 16 bits twice, wrong for any count ≥ 2¹⁶ or whose
    /// high half differs from its low half).
    #[must_use]
    pub fn encode(&self) -> [u8; REQUEST_LEN] {
        let mut out = [0u8; REQUEST_LEN];
        out[0..2].copy_from_slice(&RDT_HEADER.to_be_bytes());
        out[2..4].copy_from_slice(&self.command.code().to_be_bytes());
        out[4..8].copy_from_slice(&self.sample_count.to_be_bytes());
        out
    }

    /// Parses a request datagram (the emulator's side).
    pub fn decode(bytes: &[u8]) -> Result<Self, RdtError> {
        let b: &[u8; REQUEST_LEN] = bytes.try_into().map_err(|_| RdtError::WrongLength {
            expected: REQUEST_LEN,
            got: bytes.len(),
        })?;
        let header = u16::from_be_bytes([b[0], b[1]]);
        if header != RDT_HEADER {
            return Err(RdtError::WrongHeader(header));
        }
        let code = u16::from_be_bytes([b[2], b[3]]);
        let command = RdtCommand::from_code(code).ok_or(RdtError::UnknownCommand(code))?;
        Ok(Self {
            command,
            sample_count: u32::from_be_bytes([b[4], b[5], b[6], b[7]]),
        })
    }
}

/// A response record: `u32 rdt_sequence, u32 ft_sequence, u32 status, i32 Fx Fy Fz Tx Ty Tz`,
/// big-endian, the wrench in counts in the sensor frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RdtRecord {
    /// Sequence number of this RDT record (+1 per record sent).
    pub rdt_sequence: u32,
    /// Internal sequence number of the F/T sample.
    pub ft_sequence: u32,
    /// System status word; nonzero means a device error.
    pub status: u32,
    /// `[Fx, Fy, Fz, Tx, Ty, Tz]` in counts, sensor frame.
    pub counts_in_sensor: [i32; 6],
}

impl RdtRecord {
    /// Parses a 36-byte record; any other length is an error, never a panic.
    pub fn decode(bytes: &[u8]) -> Result<Self, RdtError> {
        let b: &[u8; RECORD_LEN] = bytes.try_into().map_err(|_| RdtError::WrongLength {
            expected: RECORD_LEN,
            got: bytes.len(),
        })?;
        let word = |i: usize| [b[4 * i], b[4 * i + 1], b[4 * i + 2], b[4 * i + 3]];
        let mut counts_in_sensor = [0i32; 6];
        for (k, c) in counts_in_sensor.iter_mut().enumerate() {
            *c = i32::from_be_bytes(word(3 + k));
        }
        Ok(Self {
            rdt_sequence: u32::from_be_bytes(word(0)),
            ft_sequence: u32::from_be_bytes(word(1)),
            status: u32::from_be_bytes(word(2)),
            counts_in_sensor,
        })
    }

    /// The 36 wire bytes (the emulator's side).
    #[must_use]
    pub fn encode(&self) -> [u8; RECORD_LEN] {
        let mut out = [0u8; RECORD_LEN];
        out[0..4].copy_from_slice(&self.rdt_sequence.to_be_bytes());
        out[4..8].copy_from_slice(&self.ft_sequence.to_be_bytes());
        out[8..12].copy_from_slice(&self.status.to_be_bytes());
        for (k, c) in self.counts_in_sensor.iter().enumerate() {
            out[12 + 4 * k..16 + 4 * k].copy_from_slice(&c.to_be_bytes());
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn start_stop_bias_requests_are_byte_exact() {
        assert_eq!(
            RdtRequest::start_streaming().encode(),
            [0x12, 0x34, 0x00, 0x02, 0x00, 0x00, 0x00, 0x00]
        );
        assert_eq!(
            RdtRequest::stop().encode(),
            [0x12, 0x34, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00]
        );
        assert_eq!(
            RdtRequest::set_bias().encode(),
            [0x12, 0x34, 0x00, 0x42, 0x00, 0x00, 0x00, 0x00]
        );
    }

    #[test]
    fn finite_sample_count_uses_all_four_bytes() {
        // 0x0001_0002 = 65538 records. The authors' pack() would send 00 02 00 02 (= 131074).
        let req = RdtRequest {
            command: RdtCommand::StartHighSpeed,
            sample_count: 65_538,
        };
        let bytes = req.encode();
        assert_eq!(bytes, [0x12, 0x34, 0x00, 0x02, 0x00, 0x01, 0x00, 0x02]);
        assert_ne!(&bytes[4..8], &[0x00, 0x02, 0x00, 0x02]);
        assert_eq!(RdtRequest::decode(&bytes), Ok(req));
    }

    #[test]
    fn request_decode_rejects_bad_input() {
        assert_eq!(
            RdtRequest::decode(&[0x12, 0x34, 0x00]),
            Err(RdtError::WrongLength {
                expected: 8,
                got: 3
            })
        );
        assert_eq!(
            RdtRequest::decode(&[0x43, 0x21, 0, 2, 0, 0, 0, 0]),
            Err(RdtError::WrongHeader(0x4321))
        );
        assert_eq!(
            RdtRequest::decode(&[0x12, 0x34, 0, 7, 0, 0, 0, 0]),
            Err(RdtError::UnknownCommand(7))
        );
    }

    #[test]
    fn record_decodes_hand_written_packet() {
        #[rustfmt::skip]
        let packet: [u8; 36] = [
            0x00, 0x00, 0x01, 0x00, // rdt_sequence 256
            0x00, 0x00, 0x00, 0x2A, // ft_sequence 42
            0x00, 0x00, 0x00, 0x00, // status 0
            0x00, 0x0F, 0x42, 0x40, // Fx 1_000_000
            0xFF, 0xF0, 0xBD, 0xC0, // Fy -1_000_000
            0x00, 0x00, 0x00, 0x01, // Fz 1
            0x80, 0x00, 0x00, 0x00, // Tx i32::MIN
            0x7F, 0xFF, 0xFF, 0xFF, // Ty i32::MAX
            0xFF, 0xFF, 0xFF, 0xFF, // Tz -1
        ];
        let rec = RdtRecord::decode(&packet).expect("valid record");
        assert_eq!(rec.rdt_sequence, 256);
        assert_eq!(rec.ft_sequence, 42);
        assert_eq!(rec.status, 0);
        assert_eq!(
            rec.counts_in_sensor,
            [1_000_000, -1_000_000, 1, i32::MIN, i32::MAX, -1]
        );
        assert_eq!(rec.encode(), packet);
    }

    #[test]
    fn record_decode_rejects_short_and_long_packets() {
        for len in [0, 8, 35, 37, 72] {
            assert_eq!(
                RdtRecord::decode(&vec![0u8; len]),
                Err(RdtError::WrongLength {
                    expected: 36,
                    got: len
                })
            );
        }
    }
}
