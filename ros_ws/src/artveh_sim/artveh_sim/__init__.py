"""Plant simulator, range-sensor emulator and MCAP recorder nodes for the articulated vehicle, with the shipped scenarios."""
