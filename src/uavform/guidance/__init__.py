"""What each UAV knows and what it commands: the information model (communication links,
navigation and object sensing), the wind field, the inverse map from the law's
accelerations to (n, phi, T) with its saturation, and the per-tick pipeline that ties the
law to them."""
