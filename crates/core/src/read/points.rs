//! TODO(helper): points reader.
use super::ReadError;
use crate::survey::Survey;

/// Read a points file.
pub fn read(name: &str, _bytes: &[u8]) -> Result<Survey, ReadError> {
    Err(ReadError { file: name.into(), line: None, entity: None, message: "points reader not written yet".into() })
}
