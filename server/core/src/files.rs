//! What reading a config file can go wrong with, for every file core reads (robot configs,
//! worlds, scenes): [`ConfigError`] names the file, the key and the bad value. At the bottom of
//! the crate: it uses nothing of it but the model's error.

use std::path::Path;

use thiserror::Error;

use crate::model::ModelError;

/// Why a robot config could not be loaded.
#[derive(Debug, Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The TOML does not parse, or has unknown or mistyped keys.
    #[error("{file}: {message}")]
    Toml {
        /// The file.
        file: String,
        /// The parser's message (it names the key and line).
        message: String,
    },
    /// A key has an invalid value.
    #[error("{file}: `{key}` = {value}: {why}")]
    Invalid {
        /// The file.
        file: String,
        /// The key.
        key: String,
        /// The offending value, as written.
        value: String,
        /// What is wrong with it.
        why: String,
    },
    /// The URDF or the chains in it are unusable.
    #[error("{file}: {source}")]
    Model {
        /// The file.
        file: String,
        /// The model error.
        source: ModelError,
    },
}

/// Reads a text file, the error naming it.
pub fn read_text(path: &Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
        file: path.display().to_string(),
        source,
    })
}

/// Parses TOML into `T`, the error naming `file`.
pub fn parse_toml<T: serde::de::DeserializeOwned>(
    text: &str,
    file: &str,
) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| ConfigError::Toml {
        file: file.to_owned(),
        message: e.to_string(),
    })
}

/// An invalid value in `file`.
pub fn invalid_value(file: &str, key: &str, value: String, why: &str) -> ConfigError {
    ConfigError::Invalid {
        file: file.to_owned(),
        key: key.to_owned(),
        value,
        why: why.to_owned(),
    }
}
