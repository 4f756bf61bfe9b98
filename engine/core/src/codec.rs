//! The one bincode configuration of every encoded payload (DESIGN §3): little-endian,
//! fixed-width integers. It is named in the `/run` metadata so a reader knows what it gets.
//! This module owns encoding only; it never touches files.

use serde::{de::DeserializeOwned, Serialize};

/// Name of the configuration, written into the `lfd.run` metadata.
pub const BINCODE_CONFIG_NAME: &str = "bincode-2.0.1/standard/little-endian/fixed-int";

type Config = bincode::config::Configuration<
    bincode::config::LittleEndian,
    bincode::config::Fixint,
    bincode::config::NoLimit,
>;

/// The configuration itself.
pub const fn config() -> Config {
    bincode::config::standard()
        .with_little_endian()
        .with_fixed_int_encoding()
}

/// Error of decoding a payload: the bytes are not a value of the expected type.
#[derive(Debug, thiserror::Error)]
#[error("cannot decode {type_name}: {source}")]
pub struct DecodeError {
    pub type_name: &'static str,
    #[source]
    pub source: bincode::error::DecodeError,
}

/// Encodes a value with the project's configuration.
pub fn encode<T: Serialize>(value: &T) -> Vec<u8> {
    // Encoding into a Vec can only fail for types serde cannot represent in bincode
    // (maps with non-string keys are fine, `serialize_any` is not); none of ours do that.
    bincode::serde::encode_to_vec(value, config()).expect("lfd payload types are bincode-encodable")
}

/// Encodes into an existing buffer (cleared first), to avoid an allocation per event.
pub fn encode_into<T: Serialize>(value: &T, buf: &mut Vec<u8>) {
    buf.clear();
    bincode::serde::encode_into_std_write(value, buf, config())
        .expect("lfd payload types are bincode-encodable");
}

/// Decodes a value, requiring that every byte is consumed.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, DecodeError> {
    let type_name = std::any::type_name::<T>();
    let (value, used) = bincode::serde::decode_from_slice::<T, _>(bytes, config())
        .map_err(|source| DecodeError { type_name, source })?;
    if used != bytes.len() {
        return Err(DecodeError {
            type_name,
            source: bincode::error::DecodeError::OtherString(format!(
                "{} trailing bytes after the value",
                bytes.len() - used
            )),
        });
    }
    Ok(value)
}
