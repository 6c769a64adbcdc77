//! The built-in scenes: the paper's cases as scene files (`hosts/cushion/scenes/`), compiled
//! into the binary. A variant is a scene file with `--set` overrides.

/// A built-in scene.
pub struct BuiltIn {
    /// Name (`cushion run NAME`).
    pub name: &'static str,
    /// The scene file's text.
    pub text: &'static str,
    /// Overrides applied to it (`key=value`, as `--set`).
    pub overrides: &'static [&'static str],
}

const fn scene(name: &'static str, text: &'static str) -> BuiltIn {
    BuiltIn {
        name,
        text,
        overrides: &[],
    }
}

const SLOSHING_AIR: &str = include_str!("../scenes/sloshing-air.toml");

/// Every built-in scene.
pub const SCENES: &[BuiltIn] = &[
    scene("dam-break-1p", include_str!("../scenes/dam-break-1p.toml")),
    scene("dam-break-2p", include_str!("../scenes/dam-break-2p.toml")),
    scene("hydrostatic", include_str!("../scenes/hydrostatic.toml")),
    scene(
        "two-layer-box",
        include_str!("../scenes/two-layer-box.toml"),
    ),
    scene("air-tube", include_str!("../scenes/air-tube.toml")),
    scene("injection-1d", include_str!("../scenes/injection-1d.toml")),
    scene("injection-2d", include_str!("../scenes/injection-2d.toml")),
    scene("water-column", include_str!("../scenes/water-column.toml")),
    scene(
        "sloshing-vented",
        include_str!("../scenes/sloshing-vented.toml"),
    ),
    scene("sloshing-air", SLOSHING_AIR),
    BuiltIn {
        name: "sloshing-air-n1.2",
        text: SLOSHING_AIR,
        overrides: &[
            "name=\"sloshing-air-n1.2\"",
            "description=\"connected-container sloshing with the air pocket (2P, n = 1.2), paper §5.4, L0 = 0.005 m\"",
            "phases.1.gas.index=1.2",
        ],
    },
    BuiltIn {
        name: "sloshing-air-n1.0",
        text: SLOSHING_AIR,
        overrides: &[
            "name=\"sloshing-air-n1.0\"",
            "description=\"connected-container sloshing with the air pocket (2P, n = 1.0, isothermal), paper §5.4, L0 = 0.005 m\"",
            "phases.1.gas.index=1.0",
        ],
    },
];

/// The built-in scene `name`.
pub fn get(name: &str) -> Option<&'static BuiltIn> {
    SCENES.iter().find(|s| s.name == name)
}

/// The names, comma-separated.
pub fn names() -> String {
    SCENES.iter().map(|s| s.name).collect::<Vec<_>>().join(", ")
}

/// The parsed scene of a built-in, its overrides applied first and then `extra`.
pub fn parse(
    b: &BuiltIn,
    extra: &[String],
) -> Result<crate::scene::Scene, crate::scene::SceneError> {
    let mut all: Vec<String> = b.overrides.iter().map(|s| s.to_string()).collect();
    all.extend_from_slice(extra);
    crate::scene::Scene::parse_with(b.text, &all)
}
