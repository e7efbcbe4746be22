"""Independent reference: every generated kernel is compared with Pinocchio."""
