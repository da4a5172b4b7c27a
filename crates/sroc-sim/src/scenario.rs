//! Scenario files (TOML): robot, initial configuration, trajectory, controller, plant, rates.
