"""Switching model predictive controller: a bank of linear MPCs on the error-dynamics model solved with OSQP, selected by measured speed and slip; also the open-loop command source."""
