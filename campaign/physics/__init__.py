"""Physics of vehicle-bridge interaction: plain functions of arrays and parameters, no I/O."""
