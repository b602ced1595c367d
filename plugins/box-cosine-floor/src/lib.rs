//! `box-cosine-floor`: the paper's haptic environment (section V-B, typos fixed) as six rows on
//! the supervised position. Parameters: see [`invar_constraints::BoxCosineFloor`].

invar_sdk::export_plugin!(invar_sdk::ConstraintPlugin<invar_constraints::SetPlugin<invar_constraints::BoxCosineFloor>>);
