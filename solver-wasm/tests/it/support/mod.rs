//! What several test modules share: meshes made in code, the shirt-on-the-cow transfer, the zoo.

pub mod meshes;
pub mod shirt_on_the_cow;
pub mod zoo;
