//! Typed CDR: a Rust message to the bytes ROS 2 puts on the wire and in bags, and back.

use crate::Message;
use crate::dynamic::CDR_LE_HEADER;

/// Errors of typed encoding and decoding.
#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    #[error("{type_name}: {source}")]
    Codec {
        type_name: &'static str,
        source: cdr_encoding::Error,
    },
    #[error("{type_name}: message shorter than its 4-byte encapsulation header")]
    NoHeader { type_name: &'static str },
    #[error("{type_name}: unsupported CDR encapsulation {header:02x?}")]
    Encapsulation {
        type_name: &'static str,
        header: [u8; 2],
    },
}

/// Serializes a message with the little-endian CDR encapsulation header.
pub fn to_bytes<M: Message>(message: &M) -> Result<Vec<u8>, CdrError> {
    let payload =
        cdr_encoding::to_vec::<M, byteorder::LittleEndian>(message).map_err(|source| {
            CdrError::Codec {
                type_name: M::TYPE_NAME,
                source,
            }
        })?;
    let mut out = Vec::with_capacity(payload.len() + 4);
    out.extend_from_slice(&CDR_LE_HEADER);
    out.extend_from_slice(&payload);
    Ok(out)
}

/// Deserializes a message from bytes that start with the encapsulation header.
pub fn from_bytes<M: Message>(bytes: &[u8]) -> Result<M, CdrError> {
    if bytes.len() < 4 {
        return Err(CdrError::NoHeader {
            type_name: M::TYPE_NAME,
        });
    }
    let codec = |source| CdrError::Codec {
        type_name: M::TYPE_NAME,
        source,
    };
    let (message, _) = match [bytes[0], bytes[1]] {
        [0x00, 0x01] => {
            cdr_encoding::from_bytes::<M, byteorder::LittleEndian>(&bytes[4..]).map_err(codec)?
        }
        [0x00, 0x00] => {
            cdr_encoding::from_bytes::<M, byteorder::BigEndian>(&bytes[4..]).map_err(codec)?
        }
        header => {
            return Err(CdrError::Encapsulation {
                type_name: M::TYPE_NAME,
                header,
            });
        }
    };
    Ok(message)
}

/// Converts between two Rust twins of one ROS type (ours and another library's) through
/// their common wire form: what one encodes, the other decodes.
pub fn recode<A: serde::Serialize, B: serde::de::DeserializeOwned>(
    value: &A,
) -> Result<B, cdr_encoding::Error> {
    let bytes = cdr_encoding::to_vec::<A, byteorder::LittleEndian>(value)?;
    let (out, _) = cdr_encoding::from_bytes::<B, byteorder::LittleEndian>(&bytes)?;
    Ok(out)
}
