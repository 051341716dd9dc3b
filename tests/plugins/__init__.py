"""Controllers and sensors written outside the package, one file each, as a user would: the
tests register them with one line (``register_controller(computed_torque.SPEC)``)."""
