//! The RTDE wire format, protocol version 2 (UR's "Real-Time Data Exchange (RTDE) Guide"; UR's
//! own Python client `rtde/rtde.py` and `rtde/serialize.py`).
//!
//! Every package, in both directions, is `u16 size` (big-endian, counting the 3-byte header
//! itself) + `u8 type` + payload. All numbers are big-endian.
//!
//! | type | code | client → controller | controller → client |
//! |---|---|---|---|
//! | `REQUEST_PROTOCOL_VERSION` | 86 `V` | `u16 version` | `u8 accepted` |
//! | `GET_URCONTROL_VERSION` | 118 `v` | — | `u32 major, minor, bugfix, build` |
//! | `TEXT_MESSAGE` | 77 `M` | `u8 n, n bytes message, u8 m, m bytes source, u8 level` | same |
//! | `DATA_PACKAGE` | 85 `U` | `u8 input recipe id` + fields | `u8 output recipe id` + fields |
//! | `CONTROL_PACKAGE_SETUP_OUTPUTS` | 79 `O` | `f64 frequency` + names, comma-separated | `u8 recipe id` + types, comma-separated |
//! | `CONTROL_PACKAGE_SETUP_INPUTS` | 73 `I` | names, comma-separated | `u8 recipe id` + types, comma-separated |
//! | `CONTROL_PACKAGE_START` | 83 `S` | — | `u8 accepted` |
//! | `CONTROL_PACKAGE_PAUSE` | 80 `P` | — | `u8 accepted` |
//!
//! In a setup reply, the type `NOT_FOUND` marks a name the controller does not know and
//! `IN_USE` an input another client (another RTDE client, a fieldbus) already writes.
//!
//! Encoding covers what a client sends, decoding what a controller sends; [`Framer`] splits a
//! TCP byte stream into packages (a package may arrive split across segments). Nothing here
//! panics on input: every decode returns a [`ProtocolError`].

use std::io::Read;

use thiserror::Error;

/// The controller's RTDE TCP port.
pub const RTDE_PORT: u16 = 30004;
/// The protocol version this crate speaks.
pub const PROTOCOL_VERSION: u16 = 2;
/// Bytes of the package header (`u16 size` + `u8 type`).
pub const HEADER_LEN: usize = 3;
/// The largest package the `u16 size` field can describe, header included.
pub const MAX_PACKAGE_LEN: usize = u16::MAX as usize;
/// The controller's limit on the comma-separated name list of one setup request (bytes).
pub const MAX_RECIPE_NAMES_LEN: usize = 2048;

/// A package type (the header's `u8 type`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PackageType {
    /// 86 `V`: negotiate the protocol version.
    RequestProtocolVersion,
    /// 118 `v`: the controller's software version.
    GetUrcontrolVersion,
    /// 77 `M`: a log message.
    TextMessage,
    /// 85 `U`: one set of recipe fields.
    DataPackage,
    /// 79 `O`: set up the output recipe.
    ControlPackageSetupOutputs,
    /// 73 `I`: set up an input recipe.
    ControlPackageSetupInputs,
    /// 83 `S`: start synchronization.
    ControlPackageStart,
    /// 80 `P`: pause synchronization.
    ControlPackagePause,
}

impl PackageType {
    /// Every package type.
    pub const ALL: [Self; 8] = [
        Self::RequestProtocolVersion,
        Self::GetUrcontrolVersion,
        Self::TextMessage,
        Self::DataPackage,
        Self::ControlPackageSetupOutputs,
        Self::ControlPackageSetupInputs,
        Self::ControlPackageStart,
        Self::ControlPackagePause,
    ];

    /// The wire code.
    #[must_use]
    pub fn code(self) -> u8 {
        match self {
            Self::RequestProtocolVersion => b'V',
            Self::GetUrcontrolVersion => b'v',
            Self::TextMessage => b'M',
            Self::DataPackage => b'U',
            Self::ControlPackageSetupOutputs => b'O',
            Self::ControlPackageSetupInputs => b'I',
            Self::ControlPackageStart => b'S',
            Self::ControlPackagePause => b'P',
        }
    }

    /// The type of a wire code, `None` if unknown.
    #[must_use]
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.code() == code)
    }

    /// The name the RTDE guide uses (`RTDE_DATA_PACKAGE`, ...).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::RequestProtocolVersion => "RTDE_REQUEST_PROTOCOL_VERSION",
            Self::GetUrcontrolVersion => "RTDE_GET_URCONTROL_VERSION",
            Self::TextMessage => "RTDE_TEXT_MESSAGE",
            Self::DataPackage => "RTDE_DATA_PACKAGE",
            Self::ControlPackageSetupOutputs => "RTDE_CONTROL_PACKAGE_SETUP_OUTPUTS",
            Self::ControlPackageSetupInputs => "RTDE_CONTROL_PACKAGE_SETUP_INPUTS",
            Self::ControlPackageStart => "RTDE_CONTROL_PACKAGE_START",
            Self::ControlPackagePause => "RTDE_CONTROL_PACKAGE_PAUSE",
        }
    }
}

/// An RTDE field type, as named in setup replies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DataType {
    /// `BOOL`: one byte, 0 or 1.
    Bool,
    /// `UINT8`.
    Uint8,
    /// `UINT32`.
    Uint32,
    /// `UINT64`.
    Uint64,
    /// `INT32`.
    Int32,
    /// `DOUBLE`: IEEE 754 binary64.
    Double,
    /// `VECTOR3D`: 3 doubles.
    Vector3d,
    /// `VECTOR6D`: 6 doubles.
    Vector6d,
    /// `VECTOR6INT32`: 6 `INT32`.
    Vector6Int32,
    /// `VECTOR6UINT32`: 6 `UINT32`.
    Vector6Uint32,
}

impl DataType {
    /// Every type.
    pub const ALL: [Self; 10] = [
        Self::Bool,
        Self::Uint8,
        Self::Uint32,
        Self::Uint64,
        Self::Int32,
        Self::Double,
        Self::Vector3d,
        Self::Vector6d,
        Self::Vector6Int32,
        Self::Vector6Uint32,
    ];

    /// The name in setup replies.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Bool => "BOOL",
            Self::Uint8 => "UINT8",
            Self::Uint32 => "UINT32",
            Self::Uint64 => "UINT64",
            Self::Int32 => "INT32",
            Self::Double => "DOUBLE",
            Self::Vector3d => "VECTOR3D",
            Self::Vector6d => "VECTOR6D",
            Self::Vector6Int32 => "VECTOR6INT32",
            Self::Vector6Uint32 => "VECTOR6UINT32",
        }
    }

    /// The type of a name, `None` if unknown (including `NOT_FOUND` and `IN_USE`).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.name() == name)
    }

    /// Encoded size in bytes.
    #[must_use]
    pub fn size(self) -> usize {
        match self {
            Self::Bool | Self::Uint8 => 1,
            Self::Uint32 | Self::Int32 => 4,
            Self::Uint64 | Self::Double => 8,
            Self::Vector3d => 24,
            Self::Vector6d => 48,
            Self::Vector6Int32 | Self::Vector6Uint32 => 24,
        }
    }
}

/// The type a setup reply gives a name the controller does not know.
pub const NOT_FOUND: &str = "NOT_FOUND";
/// The type a setup-inputs reply gives an input another client already writes.
pub const IN_USE: &str = "IN_USE";

/// Why bytes are not a valid RTDE package.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ProtocolError {
    /// A header's size is below the header's own 3 bytes: the stream cannot be resynchronized.
    #[error("RTDE package header declares {size} bytes, less than the 3-byte header")]
    BadSize {
        /// The declared size.
        size: u16,
    },
    /// A package type this protocol version does not define.
    #[error("unknown RTDE package type {code} ({code:#04x})")]
    UnknownPackageType {
        /// The header's type byte.
        code: u8,
    },
    /// A payload is shorter than its layout needs.
    #[error("{package} payload is {got} bytes, needs at least {needed}")]
    Truncated {
        /// The package being decoded.
        package: &'static str,
        /// Bytes needed.
        needed: usize,
        /// Bytes present.
        got: usize,
    },
    /// A fixed-size payload has the wrong length.
    #[error("{package} payload is {got} bytes, expected {expected}")]
    WrongPayloadLength {
        /// The package being decoded.
        package: &'static str,
        /// The layout's length.
        expected: usize,
        /// The length received.
        got: usize,
    },
    /// A text field is not UTF-8.
    #[error("{package}: {field} is not UTF-8")]
    NotUtf8 {
        /// The package being decoded.
        package: &'static str,
        /// Which field.
        field: &'static str,
    },
    /// A data package carries another recipe than the one set up.
    #[error("RTDE data package has recipe id {got}, expected {expected}")]
    UnexpectedRecipe {
        /// The recipe id set up.
        expected: u8,
        /// The id received.
        got: u8,
    },
    /// A `BOOL` field holds a byte other than 0 or 1.
    #[error("RTDE BOOL field holds {0}, expected 0 or 1")]
    BadBool(u8),
    /// A package to encode would exceed the `u16 size` field.
    #[error("RTDE package of {len} bytes exceeds the 65535-byte limit")]
    TooLong {
        /// The total length it would have.
        len: usize,
    },
    /// A recipe name list exceeds the controller's 2048-byte limit.
    #[error("RTDE recipe name list is {len} bytes, the controller accepts at most 2048")]
    RecipeTooLong {
        /// The list's length.
        len: usize,
    },
    /// A recipe name is empty or contains a comma (the list separator).
    #[error("RTDE recipe name {name:?} is empty or contains a comma")]
    BadName {
        /// The offending name.
        name: String,
    },
    /// A text message field is longer than its `u8` length prefix allows.
    #[error("RTDE text message {field} is {len} bytes, at most 255 fit")]
    TextTooLong {
        /// Which field.
        field: &'static str,
        /// Its length.
        len: usize,
    },
}

/// The severity of a text message (`u8 level` in protocol 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MessageLevel {
    /// 0: an exception.
    Exception,
    /// 1: an error.
    Error,
    /// 2: a warning.
    Warning,
    /// 3: information.
    Info,
    /// Any other code.
    Other(u8),
}

impl MessageLevel {
    /// The wire code.
    #[must_use]
    pub fn code(self) -> u8 {
        match self {
            Self::Exception => 0,
            Self::Error => 1,
            Self::Warning => 2,
            Self::Info => 3,
            Self::Other(c) => c,
        }
    }

    /// The level of a wire code.
    #[must_use]
    pub fn from_code(code: u8) -> Self {
        match code {
            0 => Self::Exception,
            1 => Self::Error,
            2 => Self::Warning,
            3 => Self::Info,
            c => Self::Other(c),
        }
    }

    /// A lower-case word for logs.
    #[must_use]
    pub fn word(self) -> &'static str {
        match self {
            Self::Exception => "exception",
            Self::Error => "error",
            Self::Warning => "warning",
            Self::Info => "info",
            Self::Other(_) => "message",
        }
    }
}

/// The controller's software version (`RTDE_GET_URCONTROL_VERSION` reply).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ControllerVersion {
    /// Major version (5 for e-Series PolyScope 5).
    pub major: u32,
    /// Minor version.
    pub minor: u32,
    /// Bug-fix version.
    pub bugfix: u32,
    /// Build number.
    pub build: u32,
}

impl std::fmt::Display for ControllerVersion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}.{}.{}.{}",
            self.major, self.minor, self.bugfix, self.build
        )
    }
}

/// A protocol-2 text message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TextMessage {
    /// The message (invalid UTF-8 replaced).
    pub message: String,
    /// Who sent it (invalid UTF-8 replaced).
    pub source: String,
    /// Its severity.
    pub level: MessageLevel,
}

/// A setup reply: the recipe id and one type per requested name, in order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SetupReply {
    /// The recipe id data packages of this recipe carry.
    pub recipe_id: u8,
    /// One type name per requested name (`DOUBLE`, ..., `NOT_FOUND`, `IN_USE`).
    pub types: Vec<String>,
}

/// A package a controller sends, decoded.
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerPackage<'a> {
    /// `V` reply.
    ProtocolVersionReply {
        /// Whether the requested version is accepted.
        accepted: bool,
    },
    /// `v` reply.
    ControllerVersion(ControllerVersion),
    /// `M`.
    TextMessage(TextMessage),
    /// `O` reply.
    SetupOutputsReply(SetupReply),
    /// `I` reply.
    SetupInputsReply(SetupReply),
    /// `S` reply.
    StartReply {
        /// Whether synchronization started.
        accepted: bool,
    },
    /// `P` reply.
    PauseReply {
        /// Whether synchronization paused.
        accepted: bool,
    },
    /// `U`: the recipe id and the raw fields, to decode with the recipe's types.
    Data {
        /// The output recipe id.
        recipe_id: u8,
        /// The fields, big-endian, in recipe order.
        fields: &'a [u8],
    },
}

fn accepted(package: PackageType, payload: &[u8]) -> Result<bool, ProtocolError> {
    match payload {
        [b] => Ok(*b != 0),
        _ => Err(ProtocolError::WrongPayloadLength {
            package: package.name(),
            expected: 1,
            got: payload.len(),
        }),
    }
}

fn setup_reply(package: PackageType, payload: &[u8]) -> Result<SetupReply, ProtocolError> {
    let (&recipe_id, list) = payload.split_first().ok_or(ProtocolError::Truncated {
        package: package.name(),
        needed: 1,
        got: 0,
    })?;
    let list = std::str::from_utf8(list).map_err(|_| ProtocolError::NotUtf8 {
        package: package.name(),
        field: "type list",
    })?;
    let types = if list.is_empty() {
        Vec::new()
    } else {
        list.split(',').map(str::to_owned).collect()
    };
    Ok(SetupReply { recipe_id, types })
}

/// Decodes a protocol-2 text message payload.
pub fn decode_text_message(payload: &[u8]) -> Result<TextMessage, ProtocolError> {
    let name = PackageType::TextMessage.name();
    let truncated = |needed: usize| ProtocolError::Truncated {
        package: name,
        needed,
        got: payload.len(),
    };
    let msg_len = usize::from(*payload.first().ok_or_else(|| truncated(1))?);
    let msg_end = 1 + msg_len;
    let message = payload
        .get(1..msg_end)
        .ok_or_else(|| truncated(msg_end + 2))?;
    let src_len = usize::from(*payload.get(msg_end).ok_or_else(|| truncated(msg_end + 2))?);
    let src_end = msg_end + 1 + src_len;
    let source = payload
        .get(msg_end + 1..src_end)
        .ok_or_else(|| truncated(src_end + 1))?;
    let level = *payload.get(src_end).ok_or_else(|| truncated(src_end + 1))?;
    if payload.len() != src_end + 1 {
        return Err(ProtocolError::WrongPayloadLength {
            package: name,
            expected: src_end + 1,
            got: payload.len(),
        });
    }
    Ok(TextMessage {
        message: String::from_utf8_lossy(message).into_owned(),
        source: String::from_utf8_lossy(source).into_owned(),
        level: MessageLevel::from_code(level),
    })
}

/// Decodes one package a controller sent, from its header type byte and payload.
pub fn decode_controller_package(
    type_code: u8,
    payload: &[u8],
) -> Result<ControllerPackage<'_>, ProtocolError> {
    let package_type = PackageType::from_code(type_code)
        .ok_or(ProtocolError::UnknownPackageType { code: type_code })?;
    Ok(match package_type {
        PackageType::RequestProtocolVersion => ControllerPackage::ProtocolVersionReply {
            accepted: accepted(package_type, payload)?,
        },
        PackageType::GetUrcontrolVersion => {
            let bytes: &[u8; 16] =
                payload
                    .try_into()
                    .map_err(|_| ProtocolError::WrongPayloadLength {
                        package: package_type.name(),
                        expected: 16,
                        got: payload.len(),
                    })?;
            let word =
                |k: usize| u32::from_be_bytes([bytes[k], bytes[k + 1], bytes[k + 2], bytes[k + 3]]);
            ControllerPackage::ControllerVersion(ControllerVersion {
                major: word(0),
                minor: word(4),
                bugfix: word(8),
                build: word(12),
            })
        }
        PackageType::TextMessage => ControllerPackage::TextMessage(decode_text_message(payload)?),
        PackageType::DataPackage => {
            let (&recipe_id, fields) = payload.split_first().ok_or(ProtocolError::Truncated {
                package: package_type.name(),
                needed: 1,
                got: 0,
            })?;
            ControllerPackage::Data { recipe_id, fields }
        }
        PackageType::ControlPackageSetupOutputs => {
            ControllerPackage::SetupOutputsReply(setup_reply(package_type, payload)?)
        }
        PackageType::ControlPackageSetupInputs => {
            ControllerPackage::SetupInputsReply(setup_reply(package_type, payload)?)
        }
        PackageType::ControlPackageStart => ControllerPackage::StartReply {
            accepted: accepted(package_type, payload)?,
        },
        PackageType::ControlPackagePause => ControllerPackage::PauseReply {
            accepted: accepted(package_type, payload)?,
        },
    })
}

/// A request a client sends (data packages are encoded by their recipe, see
/// [`begin_package`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Request<'a> {
    /// `V`: ask for a protocol version.
    RequestProtocolVersion {
        /// The version wanted.
        version: u16,
    },
    /// `v`: ask for the controller version.
    GetUrcontrolVersion,
    /// `M`: log a message on the controller.
    TextMessage {
        /// The message (at most 255 bytes).
        message: &'a str,
        /// Who sends it (at most 255 bytes).
        source: &'a str,
        /// Its severity.
        level: MessageLevel,
    },
    /// `O`: set up the output recipe.
    SetupOutputs {
        /// Output packages per second (the controller's cycle, 500 Hz on e-Series, at most).
        frequency_hz: f64,
        /// Variable names.
        names: &'a [String],
    },
    /// `I`: set up an input recipe.
    SetupInputs {
        /// Variable names.
        names: &'a [String],
    },
    /// `S`: start synchronization.
    Start,
    /// `P`: pause synchronization.
    Pause,
}

/// Appends a header for a package of `package_type` whose size is patched by
/// [`finish_package`]; returns the package's start offset in `out`.
pub fn begin_package(out: &mut Vec<u8>, package_type: PackageType) -> usize {
    let start = out.len();
    out.extend_from_slice(&[0, 0, package_type.code()]);
    start
}

/// Writes the size of the package begun at `start` (see [`begin_package`]). On
/// [`ProtocolError::TooLong`], `out` is truncated back to `start`.
pub fn finish_package(out: &mut Vec<u8>, start: usize) -> Result<(), ProtocolError> {
    let len = out.len() - start;
    match u16::try_from(len) {
        Ok(size) => {
            out[start..start + 2].copy_from_slice(&size.to_be_bytes());
            Ok(())
        }
        Err(_) => {
            out.truncate(start);
            Err(ProtocolError::TooLong { len })
        }
    }
}

fn push_names(out: &mut Vec<u8>, names: &[String]) -> Result<(), ProtocolError> {
    let mut len = 0;
    for (k, name) in names.iter().enumerate() {
        if name.is_empty() || name.contains(',') {
            return Err(ProtocolError::BadName { name: name.clone() });
        }
        len += name.len() + usize::from(k > 0);
    }
    if len > MAX_RECIPE_NAMES_LEN {
        return Err(ProtocolError::RecipeTooLong { len });
    }
    for (k, name) in names.iter().enumerate() {
        if k > 0 {
            out.push(b',');
        }
        out.extend_from_slice(name.as_bytes());
    }
    Ok(())
}

fn push_short_text(
    out: &mut Vec<u8>,
    field: &'static str,
    text: &str,
) -> Result<(), ProtocolError> {
    let len = u8::try_from(text.len()).map_err(|_| ProtocolError::TextTooLong {
        field,
        len: text.len(),
    })?;
    out.push(len);
    out.extend_from_slice(text.as_bytes());
    Ok(())
}

impl Request<'_> {
    /// The package type.
    #[must_use]
    pub fn package_type(&self) -> PackageType {
        match self {
            Self::RequestProtocolVersion { .. } => PackageType::RequestProtocolVersion,
            Self::GetUrcontrolVersion => PackageType::GetUrcontrolVersion,
            Self::TextMessage { .. } => PackageType::TextMessage,
            Self::SetupOutputs { .. } => PackageType::ControlPackageSetupOutputs,
            Self::SetupInputs { .. } => PackageType::ControlPackageSetupInputs,
            Self::Start => PackageType::ControlPackageStart,
            Self::Pause => PackageType::ControlPackagePause,
        }
    }

    /// Appends the whole package (header included) to `out`; on error `out` is unchanged.
    pub fn encode_into(&self, out: &mut Vec<u8>) -> Result<(), ProtocolError> {
        let start = begin_package(out, self.package_type());
        let body = match *self {
            Self::RequestProtocolVersion { version } => {
                out.extend_from_slice(&version.to_be_bytes());
                Ok(())
            }
            Self::GetUrcontrolVersion | Self::Start | Self::Pause => Ok(()),
            Self::TextMessage {
                message,
                source,
                level,
            } => push_short_text(out, "message", message)
                .and_then(|()| push_short_text(out, "source", source))
                .map(|()| out.push(level.code())),
            Self::SetupOutputs {
                frequency_hz,
                names,
            } => {
                out.extend_from_slice(&frequency_hz.to_be_bytes());
                push_names(out, names)
            }
            Self::SetupInputs { names } => push_names(out, names),
        };
        match body {
            Ok(()) => finish_package(out, start),
            Err(e) => {
                out.truncate(start);
                Err(e)
            }
        }
    }

    /// The whole package as a new vector.
    pub fn encode(&self) -> Result<Vec<u8>, ProtocolError> {
        let mut out = Vec::new();
        self.encode_into(&mut out)?;
        Ok(out)
    }
}

/// A big-endian cursor over the fields of a data package.
#[derive(Debug)]
pub struct FieldReader<'a> {
    bytes: &'a [u8],
    package: &'static str,
    total: usize,
}

impl<'a> FieldReader<'a> {
    /// Reads `bytes`, naming `package` in errors.
    #[must_use]
    pub fn new(bytes: &'a [u8], package: &'static str) -> Self {
        Self {
            bytes,
            package,
            total: bytes.len(),
        }
    }

    fn take<const N: usize>(&mut self) -> Result<[u8; N], ProtocolError> {
        match self.bytes.split_first_chunk::<N>() {
            Some((head, rest)) => {
                self.bytes = rest;
                Ok(*head)
            }
            None => Err(ProtocolError::Truncated {
                package: self.package,
                needed: self.total - self.bytes.len() + N,
                got: self.total,
            }),
        }
    }

    /// A `BOOL`.
    pub fn bool(&mut self) -> Result<bool, ProtocolError> {
        match self.take::<1>()? {
            [0] => Ok(false),
            [1] => Ok(true),
            [b] => Err(ProtocolError::BadBool(b)),
        }
    }

    /// A `UINT8`.
    pub fn u8(&mut self) -> Result<u8, ProtocolError> {
        Ok(self.take::<1>()?[0])
    }

    /// A `UINT32`.
    pub fn u32(&mut self) -> Result<u32, ProtocolError> {
        Ok(u32::from_be_bytes(self.take()?))
    }

    /// A `UINT64`.
    pub fn u64(&mut self) -> Result<u64, ProtocolError> {
        Ok(u64::from_be_bytes(self.take()?))
    }

    /// An `INT32`.
    pub fn i32(&mut self) -> Result<i32, ProtocolError> {
        Ok(i32::from_be_bytes(self.take()?))
    }

    /// A `DOUBLE`.
    pub fn f64(&mut self) -> Result<f64, ProtocolError> {
        Ok(f64::from_be_bytes(self.take()?))
    }

    /// A `VECTOR6D`.
    pub fn vector6d(&mut self) -> Result<[f64; 6], ProtocolError> {
        let mut v = [0.0; 6];
        for x in &mut v {
            *x = self.f64()?;
        }
        Ok(v)
    }

    /// Bytes not read yet.
    #[must_use]
    pub fn remaining(&self) -> usize {
        self.bytes.len()
    }

    /// Fails unless every byte was read.
    pub fn finish(self) -> Result<(), ProtocolError> {
        if self.bytes.is_empty() {
            Ok(())
        } else {
            Err(ProtocolError::WrongPayloadLength {
                package: self.package,
                expected: self.total - self.bytes.len(),
                got: self.total,
            })
        }
    }
}

/// One package split off a stream: its type byte and payload (header removed).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frame<'a> {
    /// The header's type byte.
    pub type_code: u8,
    /// The payload.
    pub payload: &'a [u8],
}

/// Splits a TCP byte stream into packages, keeping a partial package until the rest arrives.
/// Its buffer is reused: no allocation in steady state.
#[derive(Debug, Default)]
pub struct Framer {
    buf: Vec<u8>,
    start: usize,
}

/// Bytes the buffer grows by for one read.
const READ_CHUNK: usize = 16 * 1024;

impl Framer {
    /// An empty framer.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        self.compact();
        self.buf.extend_from_slice(bytes);
    }

    /// One `read` from `source` straight into the buffer; returns what `read` returned
    /// (`Ok(0)`: end of stream).
    pub fn read_from(&mut self, source: &mut impl Read) -> std::io::Result<usize> {
        self.compact();
        let len = self.buf.len();
        self.buf.resize(len + READ_CHUNK, 0);
        let result = source.read(&mut self.buf[len..]);
        let n = *result.as_ref().unwrap_or(&0);
        self.buf.truncate(len + n);
        result
    }

    /// Bytes buffered and not yet returned as a package.
    #[must_use]
    pub fn buffered(&self) -> usize {
        self.buf.len() - self.start
    }

    /// Whether a complete package is buffered (its header is valid or not).
    #[must_use]
    pub fn has_package(&self) -> bool {
        let rest = &self.buf[self.start..];
        match rest {
            [hi, lo, _, ..] => {
                let size = usize::from(u16::from_be_bytes([*hi, *lo]));
                size < HEADER_LEN || rest.len() >= size
            }
            _ => false,
        }
    }

    /// The next complete package, `None` until one is buffered. A size below 3 is an error
    /// that repeats (the stream cannot be resynchronized).
    pub fn next_package(&mut self) -> Result<Option<Frame<'_>>, ProtocolError> {
        let rest = &self.buf[self.start..];
        let [hi, lo, type_code, ..] = *rest else {
            return Ok(None);
        };
        let size = u16::from_be_bytes([hi, lo]);
        let len = usize::from(size);
        if len < HEADER_LEN {
            return Err(ProtocolError::BadSize { size });
        }
        if rest.len() < len {
            return Ok(None);
        }
        let begin = self.start;
        self.start += len;
        Ok(Some(Frame {
            type_code,
            payload: &self.buf[begin + HEADER_LEN..begin + len],
        }))
    }

    fn compact(&mut self) {
        if self.start == 0 {
            return;
        }
        if self.start == self.buf.len() {
            self.buf.clear();
        } else {
            self.buf.drain(..self.start);
        }
        self.start = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| (*s).to_owned()).collect()
    }

    #[test]
    fn package_type_codes_are_the_ascii_letters() {
        let codes: Vec<u8> = PackageType::ALL.iter().map(|t| t.code()).collect();
        assert_eq!(codes, [86, 118, 77, 85, 79, 73, 83, 80]);
        for t in PackageType::ALL {
            assert_eq!(PackageType::from_code(t.code()), Some(t));
        }
        assert_eq!(PackageType::from_code(0), None);
        assert_eq!(PackageType::from_code(b'X'), None);
    }

    #[test]
    fn data_type_names_and_sizes() {
        for t in DataType::ALL {
            assert_eq!(DataType::from_name(t.name()), Some(t));
        }
        assert_eq!(DataType::from_name(NOT_FOUND), None);
        assert_eq!(DataType::from_name(IN_USE), None);
        assert_eq!(DataType::from_name("double"), None);
        let sizes: Vec<usize> = DataType::ALL.iter().map(|t| t.size()).collect();
        assert_eq!(sizes, [1, 1, 4, 8, 4, 8, 24, 48, 24, 24]);
    }

    #[test]
    fn encodes_request_protocol_version() {
        let bytes = Request::RequestProtocolVersion { version: 2 }
            .encode()
            .expect("encode");
        assert_eq!(bytes, [0x00, 0x05, 0x56, 0x00, 0x02]);
    }

    #[test]
    fn encodes_empty_requests() {
        let get = Request::GetUrcontrolVersion.encode().expect("encode");
        assert_eq!(get, [0x00, 0x03, 0x76]);
        let start = Request::Start.encode().expect("encode");
        assert_eq!(start, [0x00, 0x03, 0x53]);
        let pause = Request::Pause.encode().expect("encode");
        assert_eq!(pause, [0x00, 0x03, 0x50]);
    }

    #[test]
    fn encodes_setup_outputs_with_frequency() {
        let names = names(&["timestamp", "robot_mode"]);
        let bytes = Request::SetupOutputs {
            frequency_hz: 500.0,
            names: &names,
        }
        .encode()
        .expect("encode");
        // 3 header + 8 frequency + "timestamp,robot_mode" (20) = 31 = 0x1f.
        // 500.0 = 0x407F400000000000.
        let mut want = vec![0x00, 0x1f, 0x4f, 0x40, 0x7f, 0x40, 0, 0, 0, 0, 0];
        want.extend_from_slice(b"timestamp,robot_mode");
        assert_eq!(bytes, want);
    }

    #[test]
    fn encodes_setup_inputs() {
        let names = names(&["input_int_register_24", "input_double_register_24"]);
        let bytes = Request::SetupInputs { names: &names }
            .encode()
            .expect("encode");
        // 3 + 21 + 1 + 24 = 49 = 0x31.
        let mut want = vec![0x00, 0x31, 0x49];
        want.extend_from_slice(b"input_int_register_24,input_double_register_24");
        assert_eq!(bytes, want);
    }

    #[test]
    fn encodes_text_message() {
        let bytes = Request::TextMessage {
            message: "hi",
            source: "sg",
            level: MessageLevel::Warning,
        }
        .encode()
        .expect("encode");
        assert_eq!(
            bytes,
            [0x00, 0x0a, 0x4d, 0x02, b'h', b'i', 0x02, b's', b'g', 0x02]
        );
    }

    #[test]
    fn rejects_bad_names_and_long_lists_without_writing() {
        let mut out = vec![0xaa];
        let bad = names(&["a,b"]);
        assert_eq!(
            Request::SetupInputs { names: &bad }.encode_into(&mut out),
            Err(ProtocolError::BadName {
                name: "a,b".to_owned()
            })
        );
        let empty = names(&[""]);
        assert!(matches!(
            Request::SetupInputs { names: &empty }.encode_into(&mut out),
            Err(ProtocolError::BadName { .. })
        ));
        let long: Vec<String> = (0..100)
            .map(|k| format!("input_int_register_{k}"))
            .collect();
        assert!(matches!(
            Request::SetupOutputs {
                frequency_hz: 500.0,
                names: &long
            }
            .encode_into(&mut out),
            Err(ProtocolError::RecipeTooLong { .. })
        ));
        let long_text = "x".repeat(256);
        assert!(matches!(
            Request::TextMessage {
                message: &long_text,
                source: "",
                level: MessageLevel::Info
            }
            .encode_into(&mut out),
            Err(ProtocolError::TextTooLong { len: 256, .. })
        ));
        assert_eq!(out, [0xaa], "a failed encode leaves the buffer as it was");
    }

    #[test]
    fn finish_package_rejects_more_than_u16() {
        let mut out = Vec::new();
        let start = begin_package(&mut out, PackageType::DataPackage);
        out.resize(70_000, 0);
        assert_eq!(
            finish_package(&mut out, start),
            Err(ProtocolError::TooLong { len: 70_000 })
        );
        assert!(out.is_empty());
    }

    #[test]
    fn decodes_replies() {
        assert_eq!(
            decode_controller_package(b'V', &[1]),
            Ok(ControllerPackage::ProtocolVersionReply { accepted: true })
        );
        assert_eq!(
            decode_controller_package(b'V', &[0]),
            Ok(ControllerPackage::ProtocolVersionReply { accepted: false })
        );
        assert_eq!(
            decode_controller_package(b'S', &[1]),
            Ok(ControllerPackage::StartReply { accepted: true })
        );
        assert_eq!(
            decode_controller_package(b'P', &[0]),
            Ok(ControllerPackage::PauseReply { accepted: false })
        );
        let version = [0, 0, 0, 5, 0, 0, 0, 12, 0, 0, 0, 3, 0, 1, 0xe2, 0x40];
        assert_eq!(
            decode_controller_package(b'v', &version),
            Ok(ControllerPackage::ControllerVersion(ControllerVersion {
                major: 5,
                minor: 12,
                bugfix: 3,
                build: 123_456
            }))
        );
    }

    #[test]
    fn decodes_setup_replies() {
        let mut payload = vec![7];
        payload.extend_from_slice(b"DOUBLE,VECTOR6D,NOT_FOUND");
        assert_eq!(
            decode_controller_package(b'O', &payload),
            Ok(ControllerPackage::SetupOutputsReply(SetupReply {
                recipe_id: 7,
                types: names(&["DOUBLE", "VECTOR6D", "NOT_FOUND"])
            }))
        );
        let mut payload = vec![1];
        payload.extend_from_slice(b"INT32,IN_USE");
        assert_eq!(
            decode_controller_package(b'I', &payload),
            Ok(ControllerPackage::SetupInputsReply(SetupReply {
                recipe_id: 1,
                types: names(&["INT32", "IN_USE"])
            }))
        );
        assert_eq!(
            decode_controller_package(b'I', &[3]),
            Ok(ControllerPackage::SetupInputsReply(SetupReply {
                recipe_id: 3,
                types: Vec::new()
            }))
        );
    }

    #[test]
    fn decodes_text_message_and_data() {
        let payload = [2, b'h', b'i', 4, b'R', b'T', b'D', b'E', 1];
        assert_eq!(
            decode_controller_package(b'M', &payload),
            Ok(ControllerPackage::TextMessage(TextMessage {
                message: "hi".to_owned(),
                source: "RTDE".to_owned(),
                level: MessageLevel::Error
            }))
        );
        assert_eq!(
            decode_controller_package(b'U', &[9, 1, 2, 3]),
            Ok(ControllerPackage::Data {
                recipe_id: 9,
                fields: &[1, 2, 3]
            })
        );
    }

    #[test]
    fn truncated_and_garbage_payloads_are_errors() {
        assert!(matches!(
            decode_controller_package(b'V', &[]),
            Err(ProtocolError::WrongPayloadLength { expected: 1, .. })
        ));
        assert!(matches!(
            decode_controller_package(b'S', &[1, 1]),
            Err(ProtocolError::WrongPayloadLength { got: 2, .. })
        ));
        assert!(matches!(
            decode_controller_package(b'v', &[0; 15]),
            Err(ProtocolError::WrongPayloadLength {
                expected: 16,
                got: 15,
                ..
            })
        ));
        assert!(matches!(
            decode_controller_package(b'O', &[]),
            Err(ProtocolError::Truncated { .. })
        ));
        assert!(matches!(
            decode_controller_package(b'O', &[1, 0xff, 0xfe]),
            Err(ProtocolError::NotUtf8 { .. })
        ));
        assert!(matches!(
            decode_controller_package(b'U', &[]),
            Err(ProtocolError::Truncated { .. })
        ));
        assert_eq!(
            decode_controller_package(b'X', &[]),
            Err(ProtocolError::UnknownPackageType { code: b'X' })
        );
        // Text messages cut at every length, and with a trailing byte.
        let full = [2, b'h', b'i', 1, b's', 3];
        assert!(decode_text_message(&full).is_ok());
        for cut in 0..full.len() {
            assert!(
                matches!(
                    decode_text_message(&full[..cut]),
                    Err(ProtocolError::Truncated { .. })
                ),
                "cut at {cut}"
            );
        }
        assert!(matches!(
            decode_text_message(&[2, b'h', b'i', 1, b's', 3, 0]),
            Err(ProtocolError::WrongPayloadLength { .. })
        ));
        // Every single byte and some random-looking garbage: no panic, a result.
        for code in 0..=255u8 {
            for payload in [
                &[][..],
                &[0xff][..],
                &[0xff; 40][..],
                &[0x00, 0x01, 0x02][..],
            ] {
                let _ = decode_controller_package(code, payload);
            }
        }
    }

    #[test]
    fn field_reader_reads_big_endian_and_reports_truncation() {
        let mut bytes = vec![1];
        bytes.extend_from_slice(&(-2i32).to_be_bytes());
        bytes.extend_from_slice(&7u32.to_be_bytes());
        bytes.extend_from_slice(&1.5f64.to_be_bytes());
        bytes.extend_from_slice(&9u64.to_be_bytes());
        bytes.push(200);
        let mut r = FieldReader::new(&bytes, "test");
        assert_eq!(r.bool(), Ok(true));
        assert_eq!(r.i32(), Ok(-2));
        assert_eq!(r.u32(), Ok(7));
        assert_eq!(r.f64(), Ok(1.5));
        assert_eq!(r.u64(), Ok(9));
        assert_eq!(r.u8(), Ok(200));
        assert_eq!(r.remaining(), 0);
        assert_eq!(
            r.i32(),
            Err(ProtocolError::Truncated {
                package: "test",
                needed: 30,
                got: 26
            })
        );
        assert_eq!(r.finish(), Ok(()));
        let mut r = FieldReader::new(&[2], "test");
        assert_eq!(r.bool(), Err(ProtocolError::BadBool(2)));
        let r = FieldReader::new(&[0, 0], "test");
        assert!(matches!(
            r.finish(),
            Err(ProtocolError::WrongPayloadLength { .. })
        ));
    }

    #[test]
    fn framer_reassembles_split_packages() {
        let mut stream = Vec::new();
        stream.extend_from_slice(&[0x00, 0x04, b'S', 0x01]);
        stream.extend_from_slice(&[0x00, 0x06, b'U', 0x01, 0xaa, 0xbb]);
        stream.extend_from_slice(&[0x00, 0x03, b'P']);
        // Feed one byte at a time: every package comes out whole, once, in order.
        let mut framer = Framer::new();
        let mut got = Vec::new();
        for b in &stream {
            framer.push(std::slice::from_ref(b));
            while let Some(frame) = framer.next_package().expect("valid") {
                got.push((frame.type_code, frame.payload.to_vec()));
            }
        }
        assert_eq!(
            got,
            [(b'S', vec![1]), (b'U', vec![1, 0xaa, 0xbb]), (b'P', vec![])]
        );
        assert_eq!(framer.buffered(), 0);
        assert!(!framer.has_package());
    }

    #[test]
    fn framer_reads_from_a_reader_and_rejects_bad_sizes() {
        let mut source: &[u8] = &[0x00, 0x04, b'S', 0x01, 0x00];
        let mut framer = Framer::new();
        assert_eq!(framer.read_from(&mut source).expect("read"), 5);
        assert!(framer.has_package());
        let frame = framer.next_package().expect("valid").expect("one");
        assert_eq!((frame.type_code, frame.payload), (b'S', &[1u8][..]));
        assert_eq!(framer.next_package(), Ok(None));
        assert_eq!(framer.buffered(), 1);
        framer.push(&[0x02, b'U']);
        assert!(framer.has_package());
        assert_eq!(
            framer.next_package(),
            Err(ProtocolError::BadSize { size: 2 })
        );
        assert_eq!(framer.read_from(&mut source).expect("read"), 0);
    }
}
