"""Plant simulator, range-sensor emulator and MCAP recorder nodes for the articulated vehicle;
the bag layer and the run analysis; the shipped scenarios."""
