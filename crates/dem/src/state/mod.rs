//! What a world is made of: the grains, the walls, the large body.

pub mod body;
pub mod particles;
pub mod walls;
