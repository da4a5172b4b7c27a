//! The robot files of `robots/` that wrap the public URDFs, and the PUMA with its control point
//! at the flange, built into the crate so that they load by name (`--robot ur5`) from any
//! directory.

/// One shipped robot file and the URDF it wraps.
pub(super) struct Shipped {
    /// The name it loads by.
    pub(super) name: &'static str,
    /// Its file name in `robots/`.
    pub(super) file: &'static str,
    /// Its text.
    pub(super) text: &'static str,
    /// The URDF it wraps: `(file name in robots/, text)`; `None` for a Denavit–Hartenberg file.
    pub(super) urdf: Option<(&'static str, &'static str)>,
}

/// The shipped robot files.
pub(super) const SHIPPED: [Shipped; 4] = [
    Shipped {
        name: "ur5",
        file: "ur5.toml",
        text: include_str!("../../../../robots/ur5.toml"),
        urdf: Some(("ur5_robot.urdf", include_str!("../../../../robots/ur5_robot.urdf"))),
    },
    Shipped {
        name: "panda",
        file: "panda.toml",
        text: include_str!("../../../../robots/panda.toml"),
        urdf: Some(("panda.urdf", include_str!("../../../../robots/panda.urdf"))),
    },
    Shipped {
        name: "jaco2",
        file: "jaco2.toml",
        text: include_str!("../../../../robots/jaco2.toml"),
        urdf: Some(("kinova.urdf", include_str!("../../../../robots/kinova.urdf"))),
    },
    Shipped {
        name: "puma560-flange",
        file: "puma560-flange.toml",
        text: include_str!("../../../../robots/puma560-flange.toml"),
        urdf: None,
    },
];
