//! Scene errors: one line naming the file and what is wrong with it.

use std::fmt;
use std::path::{Path, PathBuf};

#[derive(Debug)]
pub struct SceneError {
    pub file: PathBuf,
    pub message: String,
}

impl SceneError {
    pub fn new(file: &Path, message: impl Into<String>) -> SceneError {
        SceneError {
            file: file.to_path_buf(),
            message: message.into(),
        }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "scene {}: {}", self.file.display(), self.message)
    }
}

impl std::error::Error for SceneError {}
