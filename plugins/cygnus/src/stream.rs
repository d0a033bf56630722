//! The byte stream cut into packets: bytes are taken as they arrive, a packet is read wherever
//! one starts with SOH and ends with its ETB, and anything else (line noise, a packet torn by a
//! reconnected cable) is skipped up to the next SOH and counted, never read as a reading.

use crate::packet::{self, Packet, SOH};

/// Longest run of bytes kept while waiting for the rest of a packet.
const MAX_PENDING: usize = 64;

/// Cuts a byte stream into packets.
#[derive(Debug, Default)]
pub struct Framer {
    pending: Vec<u8>,
    /// Bytes skipped because they were not part of a packet.
    pub skipped: u64,
}

impl Framer {
    /// A framer with nothing pending.
    pub fn new() -> Framer {
        Framer::default()
    }

    /// Takes `bytes` and appends every whole packet they complete to `out`.
    pub fn push(&mut self, bytes: &[u8], out: &mut Vec<Packet>) {
        self.pending.extend_from_slice(bytes);
        let mut at = 0;
        loop {
            // Resynchronise on the next SOH.
            match self.pending[at..].iter().position(|b| *b == SOH) {
                Some(k) => {
                    self.skipped += k as u64;
                    at += k;
                }
                None => {
                    self.skipped += (self.pending.len() - at) as u64;
                    at = self.pending.len();
                    break;
                }
            }
            match packet::parse(&self.pending[at..]) {
                Ok(Some((p, n))) => {
                    out.push(p);
                    at += n;
                }
                Ok(None) => break,
                Err(_) => {
                    // Not a packet: this SOH was noise; look for the next.
                    self.skipped += 1;
                    at += 1;
                }
            }
        }
        self.pending.drain(..at);
        if self.pending.len() > MAX_PENDING {
            self.skipped += self.pending.len() as u64;
            self.pending.clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::packet::{ETB, Status};
    use proptest::prelude::*;

    fn reading(digits: u16) -> Packet {
        Packet::Reading {
            status: Status::from_byte(0b1100_1100),
            digits,
        }
    }

    fn all(bytes: &[u8], chunk: usize) -> (Vec<Packet>, u64) {
        let mut f = Framer::new();
        let mut out = Vec::new();
        for c in bytes.chunks(chunk.max(1)) {
            f.push(c, &mut out);
        }
        (out, f.skipped)
    }

    #[test]
    fn packets_are_read_whatever_the_chunks_they_arrive_in() {
        let mut bytes = Vec::new();
        for d in [1200u16, 1201, 5, 9999] {
            bytes.extend(reading(d).encode());
            bytes.extend(
                Packet::NoReading {
                    status: Status::from_byte(0xCD),
                }
                .encode(),
            );
        }
        for chunk in 1..bytes.len() {
            let (got, skipped) = all(&bytes, chunk);
            assert_eq!(got.len(), 8, "chunks of {chunk}");
            assert_eq!(got[0], reading(1200));
            assert_eq!(got[6], reading(9999));
            assert_eq!(skipped, 0);
        }
    }

    #[test]
    fn garbage_is_skipped_up_to_the_next_packet_and_counted() {
        let mut bytes = b"\xff\x00noise".to_vec();
        bytes.extend([SOH, 0xCC, b'1', b'2']); // torn: the cable was pulled
        bytes.extend([SOH, 0xCC, b'1', b'2', b'3', b'4', 0x42]); // no ETB
        bytes.extend(reading(1234).encode());
        bytes.extend([SOH, SOH, ETB]);
        bytes.extend(reading(1235).encode());
        let (got, skipped) = all(&bytes, 3);
        assert_eq!(
            got,
            vec![
                reading(1234),
                Packet::NoReading {
                    status: Status::from_byte(SOH)
                },
                reading(1235)
            ]
        );
        assert!(skipped >= 7 + 4, "{skipped}");
    }

    proptest! {
        /// Random bytes never panic the framer and practically never make a reading (a
        /// reading needs SOH, a status with bit 0 clear, four digits or leading spaces and
        /// ETB in a row: about 3 in 10^11 positions).
        #[test]
        fn random_bytes_never_panic_and_never_read(bytes in proptest::collection::vec(any::<u8>(), 0..4096), chunk in 1usize..64) {
            let (got, _) = all(&bytes, chunk);
            prop_assert!(got.iter().all(|p| matches!(p, Packet::NoReading { .. })), "{got:?}");
        }

        /// Packets embedded in garbage (bytes that never hold SOH) are all found.
        #[test]
        fn packets_in_garbage_are_all_found(noise in proptest::collection::vec(2u8..=255, 0..40), values in proptest::collection::vec(0u16..10000, 1..20)) {
            let mut bytes = Vec::new();
            for v in &values {
                bytes.extend(&noise);
                bytes.extend(reading(*v).encode());
            }
            let (got, _) = all(&bytes, 5);
            let read: Vec<u16> = got.iter().filter_map(|p| match p { Packet::Reading { digits, .. } => Some(*digits), _ => None }).collect();
            prop_assert_eq!(read, values);
        }
    }
}
