//! The Dynamixel servo bus protocols, 1.0 and 2.0 (docs/robots.md has each packet's bytes): the
//! instructions the driver uses as a typed [`Request`], status packets as [`Status`], and both
//! directions of the wire format, so that the driver and the bus simulator share one codec.
//!
//! - **Protocol 1.0** (AX and MX servos as the Poppy Humanoid ships them): `FF FF id length
//!   instruction params… checksum`, where length counts the instruction, the parameters and the
//!   checksum, and the checksum is the inverted low byte of the sum from the id on. Addresses and
//!   lengths are one byte.
//! - **Protocol 2.0** (X-series, OP3): `FF FF FD 00 id length(2) instruction params… crc(2)`,
//!   little-endian, the CRC-16 over everything before it ([`crc16`]). In the instruction and
//!   parameters, an `FF FF FD` that would look like a header is followed by one more `FD` (byte
//!   stuffing); the length and the CRC count the stuffed bytes. Addresses and lengths are two
//!   bytes.
//!
//! A status packet answers one servo's instruction: 1.0 puts its error bits where the
//! instruction was; 2.0 sends instruction `0x55`, then an error byte, then the parameters.

pub mod driver;
pub mod model;
pub mod servo;
pub mod servos;
pub mod sim;

/// The id every servo takes an instruction for (none answers it).
pub const BROADCAST: u8 = 0xFE;
/// The highest id a servo can have.
pub const MAX_ID: u8 = 0xFD;

/// Instruction codes.
pub mod instruction {
    /// Is a servo there? It answers with its model (2.0).
    pub const PING: u8 = 0x01;
    /// Read bytes of one servo's control table.
    pub const READ: u8 = 0x02;
    /// Write bytes to one servo's control table.
    pub const WRITE: u8 = 0x03;
    /// Restart the servo.
    pub const REBOOT: u8 = 0x08;
    /// 2.0's status packet.
    pub const STATUS: u8 = 0x55;
    /// Read the same bytes of several servos, each answering in turn (2.0).
    pub const SYNC_READ: u8 = 0x82;
    /// Write the same bytes of several servos in one packet.
    pub const SYNC_WRITE: u8 = 0x83;
    /// Read different bytes of several servos, each answering in turn.
    pub const BULK_READ: u8 = 0x92;
}

/// Which of the two protocols a bus speaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Protocol {
    /// Protocol 1.0.
    V1,
    /// Protocol 2.0.
    V2,
}

impl Protocol {
    /// The largest address (and read length) the protocol can say.
    pub fn max_address(self) -> u16 {
        match self {
            Protocol::V1 => u16::from(u8::MAX),
            Protocol::V2 => u16::MAX,
        }
    }
}

/// One packet as it travels: whom it is for (or from), its instruction (2.0's status: `0x55`;
/// 1.0's status: its error bits) and its parameters, unstuffed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Packet {
    /// The servo's id, or [`BROADCAST`].
    pub id: u8,
    /// The instruction byte.
    pub instruction: u8,
    /// The parameters.
    pub params: Vec<u8>,
}

/// Why a packet cannot be built or read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PacketError {
    /// An instruction the protocol does not have (2.0's sync read in 1.0).
    #[error("protocol {protocol:?} has no {what}")]
    NotInProtocol {
        /// The protocol.
        protocol: Protocol,
        /// The instruction.
        what: &'static str,
    },
    /// An address or length past what the protocol can say.
    #[error("{what} {value} is past protocol {protocol:?}'s {max}")]
    TooLarge {
        /// What is too large.
        what: &'static str,
        /// Its value.
        value: usize,
        /// The protocol.
        protocol: Protocol,
        /// The largest allowed.
        max: usize,
    },
    /// A sync write item whose data is not the sync write's length.
    #[error("servo {id}'s data is {got} bytes, the sync write's length is {length}")]
    ItemLength {
        /// The servo.
        id: u8,
        /// Its data's length.
        got: usize,
        /// The sync write's.
        length: u16,
    },
    /// A servo id past [`MAX_ID`] (and not the broadcast id where that is allowed).
    #[error("id {0} is not a servo's (0..={MAX_ID})")]
    BadId(u8),
    /// The checksum or CRC does not match the bytes.
    #[error("bad {}: the packet says {said:#06x}, its bytes give {computed:#06x}", if *protocol == Protocol::V1 { "checksum" } else { "CRC" })]
    Checksum {
        /// The protocol.
        protocol: Protocol,
        /// What the packet carried.
        said: u16,
        /// What its bytes give.
        computed: u16,
    },
    /// A packet whose parameters do not fit its instruction.
    #[error("instruction {instruction:#04x}: {message}")]
    Malformed {
        /// The instruction.
        instruction: u8,
        /// What is wrong.
        message: String,
    },
}

/// 2.0's CRC-16: polynomial 0x8005, initial value 0, most significant bit first, no final XOR.
pub fn crc16(bytes: &[u8]) -> u16 {
    bytes.iter().fold(0u16, |crc, &b| {
        (0..8).fold(crc ^ (u16::from(b) << 8), |c, _| {
            if c & 0x8000 != 0 {
                (c << 1) ^ 0x8005
            } else {
                c << 1
            }
        })
    })
}

/// 1.0's checksum: the inverted low byte of the bytes' sum.
pub fn checksum(bytes: &[u8]) -> u8 {
    !bytes.iter().fold(0u8, |s, &b| s.wrapping_add(b))
}

const HEADER_V2: [u8; 4] = [0xFF, 0xFF, 0xFD, 0x00];

impl Packet {
    /// The packet's bytes on the wire.
    pub fn encode(&self, protocol: Protocol) -> Result<Vec<u8>, PacketError> {
        match protocol {
            Protocol::V1 => {
                let length = self.params.len() + 2;
                if length > usize::from(u8::MAX) {
                    return Err(PacketError::TooLarge {
                        what: "packet length",
                        value: length,
                        protocol,
                        max: usize::from(u8::MAX),
                    });
                }
                let mut out = vec![0xFF, 0xFF, self.id, length as u8, self.instruction];
                out.extend_from_slice(&self.params);
                out.push(checksum(&out[2..]));
                Ok(out)
            }
            Protocol::V2 => {
                let mut body = Vec::with_capacity(self.params.len() + 4);
                for &b in std::iter::once(&self.instruction).chain(&self.params) {
                    body.push(b);
                    if body.ends_with(&[0xFF, 0xFF, 0xFD]) {
                        body.push(0xFD);
                    }
                }
                let length = body.len() + 2;
                if length > usize::from(u16::MAX) {
                    return Err(PacketError::TooLarge {
                        what: "packet length",
                        value: length,
                        protocol,
                        max: usize::from(u16::MAX),
                    });
                }
                let mut out = HEADER_V2.to_vec();
                out.push(self.id);
                out.extend_from_slice(&(length as u16).to_le_bytes());
                out.extend_from_slice(&body);
                out.extend_from_slice(&crc16(&out).to_le_bytes());
                Ok(out)
            }
        }
    }
}

/// What reading a packet from the front of a byte stream found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Read {
    /// A whole packet, and how many bytes it took.
    Packet(Packet, usize),
    /// Not enough bytes yet: read more and try again.
    More,
    /// The bytes there are no good packet: drop `skip` bytes and try again (the error says why;
    /// bytes before any header are skipped silently).
    Bad {
        /// Bytes to drop.
        skip: usize,
        /// Why, when there was a packet to find fault with.
        error: Option<PacketError>,
    },
}

/// Reads the packet at the front of `bytes`.
pub fn read(protocol: Protocol, bytes: &[u8]) -> Read {
    let header: &[u8] = match protocol {
        Protocol::V1 => &[0xFF, 0xFF],
        Protocol::V2 => &HEADER_V2,
    };
    // Line noise before a header goes; a header cut short at the end waits for the rest.
    let start = (0..bytes.len())
        .find(|&i| {
            let rest = &bytes[i..];
            rest.starts_with(header) || header.starts_with(rest)
        })
        .unwrap_or(bytes.len());
    if start > 0 {
        return Read::Bad {
            skip: start,
            error: None,
        };
    }
    match protocol {
        Protocol::V1 => read_v1(bytes),
        Protocol::V2 => read_v2(bytes),
    }
}

fn read_v1(bytes: &[u8]) -> Read {
    let [_, _, id, length, ..] = *bytes else {
        return Read::More;
    };
    if id == 0xFF || length < 2 {
        // `FF FF FF …`: the header starts one byte later.
        return Read::Bad {
            skip: 1,
            error: None,
        };
    }
    let end = 4 + usize::from(length);
    if bytes.len() < end {
        return Read::More;
    }
    let computed = checksum(&bytes[2..end - 1]);
    if computed != bytes[end - 1] {
        return Read::Bad {
            skip: 2,
            error: Some(PacketError::Checksum {
                protocol: Protocol::V1,
                said: u16::from(bytes[end - 1]),
                computed: u16::from(computed),
            }),
        };
    }
    Read::Packet(
        Packet {
            id,
            instruction: bytes[4],
            params: bytes[5..end - 1].to_vec(),
        },
        end,
    )
}

fn read_v2(bytes: &[u8]) -> Read {
    let [_, _, _, _, id, l0, l1, ..] = *bytes else {
        return Read::More;
    };
    let length = usize::from(u16::from_le_bytes([l0, l1]));
    if id == 0xFF || length < 3 {
        return Read::Bad {
            skip: 1,
            error: None,
        };
    }
    let end = 7 + length;
    if bytes.len() < end {
        return Read::More;
    }
    let said = u16::from_le_bytes([bytes[end - 2], bytes[end - 1]]);
    let computed = crc16(&bytes[..end - 2]);
    if said != computed {
        return Read::Bad {
            skip: 4,
            error: Some(PacketError::Checksum {
                protocol: Protocol::V2,
                said,
                computed,
            }),
        };
    }
    // The encoder put an FD after every FF FF FD of what it had written: read the same way, the
    // byte after an FF FF FD of the stuffed stream is that FD.
    let stuffed = &bytes[7..end - 2];
    let mut body = Vec::with_capacity(stuffed.len());
    for (i, &b) in stuffed.iter().enumerate() {
        if i >= 3 && stuffed[i - 3..i] == [0xFF, 0xFF, 0xFD] {
            if b != 0xFD {
                return Read::Bad {
                    skip: end,
                    error: Some(PacketError::Malformed {
                        instruction: stuffed[0],
                        message: format!("FF FF FD at byte {} is not stuffed", 7 + i - 3),
                    }),
                };
            }
            continue;
        }
        body.push(b);
    }
    Read::Packet(
        Packet {
            id,
            instruction: body[0],
            params: body[1..].to_vec(),
        },
        end,
    )
}

/// An instruction to the servos, as the driver sends it and the simulator takes it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Request {
    /// Is servo `id` there?
    Ping {
        /// The servo.
        id: u8,
    },
    /// `length` bytes of servo `id`'s control table from `address`.
    Read {
        /// The servo.
        id: u8,
        /// The first byte's address.
        address: u16,
        /// How many bytes.
        length: u16,
    },
    /// `data` into servo `id`'s control table from `address`.
    Write {
        /// The servo (or [`BROADCAST`]).
        id: u8,
        /// The first byte's address.
        address: u16,
        /// The bytes.
        data: Vec<u8>,
    },
    /// The same `length` bytes from `address`, a value per servo, in one packet (a whole pose's
    /// goal positions).
    SyncWrite {
        /// The first byte's address.
        address: u16,
        /// Bytes per servo.
        length: u16,
        /// Each servo and its bytes.
        items: Vec<(u8, Vec<u8>)>,
    },
    /// The same `length` bytes from `address` of each servo of `ids`, which answer in that
    /// order (2.0).
    SyncRead {
        /// The first byte's address.
        address: u16,
        /// Bytes per servo.
        length: u16,
        /// The servos.
        ids: Vec<u8>,
    },
    /// Each servo's own bytes, `(id, address, length)`, answered in that order.
    BulkRead {
        /// The servos and what to read of each.
        items: Vec<(u8, u16, u16)>,
    },
    /// Restart servo `id`.
    Reboot {
        /// The servo.
        id: u8,
    },
}

impl Request {
    /// The request as a packet of `protocol`.
    pub fn packet(&self, protocol: Protocol) -> Result<Packet, PacketError> {
        let v1 = protocol == Protocol::V1;
        let wide = |what: &'static str, v: u16| -> Result<Vec<u8>, PacketError> {
            if v > protocol.max_address() {
                return Err(PacketError::TooLarge {
                    what,
                    value: usize::from(v),
                    protocol,
                    max: usize::from(protocol.max_address()),
                });
            }
            Ok(if v1 {
                vec![v as u8]
            } else {
                v.to_le_bytes().to_vec()
            })
        };
        let servo = |id: u8| {
            if id > MAX_ID {
                Err(PacketError::BadId(id))
            } else {
                Ok(id)
            }
        };
        let (id, instruction, params) = match self {
            Request::Ping { id } => (*id, instruction::PING, Vec::new()),
            Request::Read {
                id,
                address,
                length,
            } => {
                let mut p = wide("address", *address)?;
                p.extend(wide("length", *length)?);
                (servo(*id)?, instruction::READ, p)
            }
            Request::Write { id, address, data } => {
                let mut p = wide("address", *address)?;
                p.extend_from_slice(data);
                (*id, instruction::WRITE, p)
            }
            Request::SyncWrite {
                address,
                length,
                items,
            } => {
                let mut p = wide("address", *address)?;
                p.extend(wide("length", *length)?);
                for (id, data) in items {
                    if data.len() != usize::from(*length) {
                        return Err(PacketError::ItemLength {
                            id: *id,
                            got: data.len(),
                            length: *length,
                        });
                    }
                    p.push(servo(*id)?);
                    p.extend_from_slice(data);
                }
                (BROADCAST, instruction::SYNC_WRITE, p)
            }
            Request::SyncRead {
                address,
                length,
                ids,
            } => {
                if v1 {
                    return Err(PacketError::NotInProtocol {
                        protocol,
                        what: "sync read (use a bulk read)",
                    });
                }
                let mut p = wide("address", *address)?;
                p.extend(wide("length", *length)?);
                for &id in ids {
                    p.push(servo(id)?);
                }
                (BROADCAST, instruction::SYNC_READ, p)
            }
            Request::BulkRead { items } => {
                // 1.0 (MX): a zero, then length, id, address per servo; 2.0: id, address,
                // length.
                let mut p = if v1 { vec![0] } else { Vec::new() };
                for &(id, address, length) in items {
                    let (id, address, length) = (
                        servo(id)?,
                        wide("address", address)?,
                        wide("length", length)?,
                    );
                    if v1 {
                        p.extend(length);
                        p.push(id);
                        p.extend(address);
                    } else {
                        p.push(id);
                        p.extend(address);
                        p.extend(length);
                    }
                }
                (BROADCAST, instruction::BULK_READ, p)
            }
            Request::Reboot { id } => (*id, instruction::REBOOT, Vec::new()),
        };
        Ok(Packet {
            id,
            instruction,
            params,
        })
    }

    /// The request's bytes on the wire.
    pub fn encode(&self, protocol: Protocol) -> Result<Vec<u8>, PacketError> {
        self.packet(protocol)?.encode(protocol)
    }

    /// The request a packet carries (the simulator's side).
    pub fn from_packet(protocol: Protocol, packet: &Packet) -> Result<Request, PacketError> {
        let v1 = protocol == Protocol::V1;
        let step = if v1 { 1 } else { 2 };
        let p = &packet.params;
        let bad = |message: String| PacketError::Malformed {
            instruction: packet.instruction,
            message,
        };
        let word = |at: usize| -> Result<u16, PacketError> {
            let bytes = p
                .get(at..at + step)
                .ok_or_else(|| bad(format!("{} parameter bytes are too few", p.len())))?;
            Ok(if v1 {
                u16::from(bytes[0])
            } else {
                u16::from_le_bytes([bytes[0], bytes[1]])
            })
        };
        let id = packet.id;
        Ok(match packet.instruction {
            instruction::PING => Request::Ping { id },
            instruction::READ => Request::Read {
                id,
                address: word(0)?,
                length: word(step)?,
            },
            instruction::WRITE => Request::Write {
                id,
                address: word(0)?,
                data: p[step..].to_vec(),
            },
            instruction::REBOOT => Request::Reboot { id },
            instruction::SYNC_WRITE => {
                let (address, length) = (word(0)?, word(step)?);
                let each = 1 + usize::from(length);
                let rest = &p[2 * step..];
                if !rest.len().is_multiple_of(each) {
                    return Err(bad(format!(
                        "{} bytes of items are not a whole number of {each}-byte items",
                        rest.len()
                    )));
                }
                Request::SyncWrite {
                    address,
                    length,
                    items: rest.chunks(each).map(|c| (c[0], c[1..].to_vec())).collect(),
                }
            }
            instruction::SYNC_READ if !v1 => Request::SyncRead {
                address: word(0)?,
                length: word(step)?,
                ids: p[2 * step..].to_vec(),
            },
            instruction::BULK_READ => {
                let (rest, each) = if v1 {
                    (p.get(1..).unwrap_or_default(), 3)
                } else {
                    (&p[..], 5)
                };
                if !rest.len().is_multiple_of(each) {
                    return Err(bad(format!(
                        "{} bytes of items are not a whole number of {each}-byte items",
                        rest.len()
                    )));
                }
                let items = rest
                    .chunks(each)
                    .map(|c| {
                        if v1 {
                            (c[1], u16::from(c[2]), u16::from(c[0]))
                        } else {
                            (
                                c[0],
                                u16::from_le_bytes([c[1], c[2]]),
                                u16::from_le_bytes([c[3], c[4]]),
                            )
                        }
                    })
                    .collect();
                Request::BulkRead { items }
            }
            other => {
                return Err(bad(format!(
                    "instruction {other:#04x} is not one adverb uses"
                )));
            }
        })
    }

    /// The servos that answer, in order, and how many parameter bytes each status carries: none
    /// for a broadcast write or a sync write.
    pub fn answers(&self, protocol: Protocol) -> Vec<(u8, usize)> {
        let one = |id: u8, n: usize| {
            if id == BROADCAST {
                vec![]
            } else {
                vec![(id, n)]
            }
        };
        match self {
            Request::Ping { id } => one(*id, if protocol == Protocol::V1 { 0 } else { 3 }),
            Request::Read { id, length, .. } => one(*id, usize::from(*length)),
            Request::Write { id, .. } | Request::Reboot { id } => one(*id, 0),
            Request::SyncWrite { .. } => vec![],
            Request::SyncRead { length, ids, .. } => {
                ids.iter().map(|&id| (id, usize::from(*length))).collect()
            }
            Request::BulkRead { items } => items
                .iter()
                .map(|&(id, _, length)| (id, usize::from(length)))
                .collect(),
        }
    }
}

/// A servo's answer: its id, its error byte and the parameters (a read's bytes, a ping's model
/// and firmware).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Status {
    /// The servo.
    pub id: u8,
    /// The error byte: see [`Status::faults`].
    pub error: u8,
    /// The parameters.
    pub params: Vec<u8>,
}

impl Status {
    /// The status as a packet of `protocol`.
    pub fn packet(&self, protocol: Protocol) -> Packet {
        match protocol {
            Protocol::V1 => Packet {
                id: self.id,
                instruction: self.error,
                params: self.params.clone(),
            },
            Protocol::V2 => Packet {
                id: self.id,
                instruction: instruction::STATUS,
                params: std::iter::once(self.error)
                    .chain(self.params.iter().copied())
                    .collect(),
            },
        }
    }

    /// The status a packet carries (the driver's side).
    pub fn from_packet(protocol: Protocol, packet: &Packet) -> Result<Status, PacketError> {
        match protocol {
            Protocol::V1 => Ok(Status {
                id: packet.id,
                error: packet.instruction,
                params: packet.params.clone(),
            }),
            Protocol::V2 => match (packet.instruction, packet.params.split_first()) {
                (instruction::STATUS, Some((&error, params))) => Ok(Status {
                    id: packet.id,
                    error,
                    params: params.to_vec(),
                }),
                _ => Err(PacketError::Malformed {
                    instruction: packet.instruction,
                    message: "a status packet is instruction 0x55 with an error byte".into(),
                }),
            },
        }
    }

    /// What the error byte says, in words; empty when all is well.
    ///
    /// 1.0: one bit a fault (input voltage, angle limit, overheating, range, checksum,
    /// overload, instruction). 2.0: bit 7 is the hardware alert (the servo's Hardware Error
    /// Status register says which), bits 0–6 the instruction's error number.
    pub fn faults(&self, protocol: Protocol) -> Vec<&'static str> {
        match protocol {
            Protocol::V1 => [
                "input voltage out of range",
                "goal outside the angle limits",
                "overheating",
                "value out of range",
                "instruction checksum wrong",
                "overload",
                "unknown instruction",
            ]
            .iter()
            .enumerate()
            .filter(|&(bit, _)| self.error & (1 << bit) != 0)
            .map(|(_, &what)| what)
            .collect(),
            Protocol::V2 => {
                let mut out = Vec::new();
                if self.error & 0x80 != 0 {
                    out.push("hardware alert (read Hardware Error Status)");
                }
                match self.error & 0x7F {
                    0 => {}
                    1 => out.push("the instruction failed"),
                    2 => out.push("unknown instruction"),
                    3 => out.push("instruction CRC wrong"),
                    4 => out.push("value out of range"),
                    5 => out.push("data too short"),
                    6 => out.push("value past a limit"),
                    7 => out.push("no access (read-only, or torque is on)"),
                    _ => out.push("an unknown error number"),
                }
                out
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn packet(id: u8, instruction: u8, params: &[u8]) -> Packet {
        Packet {
            id,
            instruction,
            params: params.to_vec(),
        }
    }

    #[test]
    fn a_header_in_the_parameters_is_stuffed_and_read_back() {
        // FF FF FD in the data gets one FD more; the length counts it, reading drops it.
        let p = packet(
            1,
            instruction::WRITE,
            &[0x74, 0x00, 0xFF, 0xFF, 0xFD, 0xFD, 0x00],
        );
        let bytes = p.encode(Protocol::V2).unwrap();
        assert_eq!(
            bytes[7..bytes.len() - 2],
            [0x03, 0x74, 0x00, 0xFF, 0xFF, 0xFD, 0xFD, 0xFD, 0x00]
        );
        assert_eq!(bytes[5], 9 + 2);
        assert_eq!(read(Protocol::V2, &bytes), Read::Packet(p, bytes.len()));
    }

    #[test]
    fn noise_before_a_packet_is_skipped_and_a_bad_one_named() {
        let good = packet(3, instruction::PING, &[])
            .encode(Protocol::V2)
            .unwrap();
        let mut line = vec![0x00, 0x12, 0xFF];
        line.extend(&good);
        // FF FF FF FD 00 …: the header is the last FF's.
        assert_eq!(
            read(Protocol::V2, &line),
            Read::Bad {
                skip: 3,
                error: None
            }
        );
        assert!(matches!(read(Protocol::V2, &line[3..]), Read::Packet(_, n) if n == good.len()));
        // Cut short: wait for more. One bit wrong: the CRC says so.
        assert_eq!(read(Protocol::V2, &good[..6]), Read::More);
        assert_eq!(read(Protocol::V2, &good[..2]), Read::More);
        let mut bad = good.clone();
        bad[7] ^= 0x10;
        let Read::Bad { error: Some(e), .. } = read(Protocol::V2, &bad) else {
            panic!()
        };
        assert!(e.to_string().starts_with("bad CRC"), "{e}");
        let mut bad = packet(3, instruction::PING, &[])
            .encode(Protocol::V1)
            .unwrap();
        bad[4] ^= 1;
        let Read::Bad { error: Some(e), .. } = read(Protocol::V1, &bad) else {
            panic!()
        };
        assert!(e.to_string().starts_with("bad checksum"), "{e}");
    }

    #[test]
    fn requests_the_protocol_cannot_say_are_refused() {
        let sync_read = Request::SyncRead {
            address: 36,
            length: 2,
            ids: vec![1],
        };
        assert!(matches!(
            sync_read.encode(Protocol::V1),
            Err(PacketError::NotInProtocol { .. })
        ));
        let far = Request::Read {
            id: 1,
            address: 300,
            length: 2,
        };
        assert!(far.encode(Protocol::V2).is_ok());
        let e = far.encode(Protocol::V1).unwrap_err();
        assert_eq!(e.to_string(), "address 300 is past protocol V1's 255");
        let short = Request::SyncWrite {
            address: 30,
            length: 2,
            items: vec![(1, vec![0])],
        };
        assert!(matches!(
            short.encode(Protocol::V1),
            Err(PacketError::ItemLength { .. })
        ));
        let id = Request::Read {
            id: 0xFE,
            address: 36,
            length: 2,
        };
        assert_eq!(id.encode(Protocol::V1), Err(PacketError::BadId(0xFE)));
    }

    #[test]
    fn status_faults_are_named() {
        let s = Status {
            id: 7,
            error: 0x24,
            params: vec![],
        };
        assert_eq!(s.faults(Protocol::V1), ["overheating", "overload"]);
        let s = Status {
            id: 3,
            error: 0x84,
            params: vec![],
        };
        assert_eq!(
            s.faults(Protocol::V2),
            [
                "hardware alert (read Hardware Error Status)",
                "value out of range"
            ]
        );
        assert!(
            Status {
                id: 1,
                error: 0,
                params: vec![]
            }
            .faults(Protocol::V2)
            .is_empty()
        );
    }

    fn request() -> impl Strategy<Value = Request> {
        let id = 0u8..=MAX_ID;
        let small = 0u16..=255;
        prop_oneof![
            id.clone().prop_map(|id| Request::Ping { id }),
            (id.clone(), small.clone(), small.clone()).prop_map(|(id, address, length)| {
                Request::Read {
                    id,
                    address,
                    length,
                }
            }),
            (
                id.clone(),
                small.clone(),
                proptest::collection::vec(any::<u8>(), 0..40)
            )
                .prop_map(|(id, address, data)| Request::Write { id, address, data }),
            (
                small.clone(),
                1u16..5,
                proptest::collection::vec(id.clone(), 0..25)
            )
                .prop_flat_map(|(address, length, ids)| {
                    let n = ids.len();
                    proptest::collection::vec(
                        proptest::collection::vec(any::<u8>(), usize::from(length)),
                        n,
                    )
                    .prop_map(move |data| Request::SyncWrite {
                        address,
                        length,
                        items: ids.iter().copied().zip(data).collect(),
                    })
                }),
            proptest::collection::vec((id.clone(), small.clone(), small), 0..25)
                .prop_map(|items| Request::BulkRead { items }),
            id.prop_map(|id| Request::Reboot { id }),
        ]
    }

    proptest! {
        /// Every request the driver can send reads back as itself, in either protocol, whatever
        /// its bytes (stuffing included).
        #[test]
        fn requests_read_back_as_sent(r in request(), v2 in any::<bool>()) {
            let protocol = if v2 { Protocol::V2 } else { Protocol::V1 };
            let bytes = r.encode(protocol).unwrap();
            let Read::Packet(p, n) = read(protocol, &bytes) else {
                panic!("{bytes:02X?} did not read back");
            };
            prop_assert_eq!(n, bytes.len());
            prop_assert_eq!(Request::from_packet(protocol, &p).unwrap(), r);
        }

        /// A status reads back as sent.
        #[test]
        fn statuses_read_back_as_sent(
            id in 0u8..=MAX_ID, error in any::<u8>(), params in proptest::collection::vec(any::<u8>(), 0..8), v2 in any::<bool>()
        ) {
            let protocol = if v2 { Protocol::V2 } else { Protocol::V1 };
            let s = Status { id, error, params };
            let bytes = s.packet(protocol).encode(protocol).unwrap();
            let Read::Packet(p, _) = read(protocol, &bytes) else { panic!("{bytes:02X?}") };
            prop_assert_eq!(Status::from_packet(protocol, &p).unwrap(), s);
        }
    }
}
