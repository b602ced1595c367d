//! `cylinder-sector`: the paper's trajectory-supervision workspace (eq. 20) as six rows on the
//! supervised position. Parameters: see [`invar_constraints::CylinderSector`].

invar_sdk::export_plugin!(invar_sdk::ConstraintPlugin<invar_constraints::SetPlugin<invar_constraints::CylinderSector>>);
