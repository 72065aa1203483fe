"""Robot model files beyond the bundled MJCF: URDF preparation (package:// meshes,
transmissions, locked joints), the catalogue of bundled robot names and the TCP choice.
:func:`bcfe_tools.robot.load_robot` is the entry point; docs/robots.md the user's view."""
