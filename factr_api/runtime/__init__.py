"""The loops that wire plugins together: teleop, record, train, evaluate."""
