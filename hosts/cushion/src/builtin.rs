//! The built-in scenes: the paper's cases as scene files (`hosts/cushion/scenes/`), compiled
//! into the binary.

/// (name, TOML text) of every built-in scene.
pub const SCENES: &[(&str, &str)] = &[
    ("dam-break-2p", include_str!("../scenes/dam-break-2p.toml")),
    ("dam-break-1p", include_str!("../scenes/dam-break-1p.toml")),
    ("hydrostatic", include_str!("../scenes/hydrostatic.toml")),
    (
        "two-layer-box",
        include_str!("../scenes/two-layer-box.toml"),
    ),
    ("air-tube", include_str!("../scenes/air-tube.toml")),
    ("injection-1d", include_str!("../scenes/injection-1d.toml")),
    ("injection-2d", include_str!("../scenes/injection-2d.toml")),
    ("water-column", include_str!("../scenes/water-column.toml")),
];

/// The TOML text of the built-in scene `name`.
pub fn get(name: &str) -> Option<&'static str> {
    SCENES.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// The names, comma-separated.
pub fn names() -> String {
    SCENES
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}
