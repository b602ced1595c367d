//! The host's integration tests, one binary (one link, one process whose threads share the
//! loaded plugin libraries): each module is one subject.

mod arms;
mod c_plugin;
mod common;
mod external;
mod external_plant;
mod faults;
mod fuzz;
mod gamma;
mod hostile;
mod imports;
mod joints;
mod limits;
mod obstacles;
mod plant_server;
mod redundant;
mod robustness;
mod scene_errors;
mod scenes;
mod self_collision;
mod snapshot;
