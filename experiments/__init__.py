"""The paper's simulations (a)-(l): figure extraction, calibration and reproduction scripts."""
