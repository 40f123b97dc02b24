//! Workspace integration tests (end-to-end on real SUMO, CLI).
