"""Configuration: the scenario and study schemas, their loading and validation, and the
generators of formations and communication graphs for n UAVs."""
