"""Formation guidance laws. ``wang_xin_2013`` is the paper's law (43)."""
