"""Independent reference solutions used only by the tests (not part of the tbi package)."""
