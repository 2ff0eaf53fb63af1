"""Drawing scenes: the schematic egocentric renderer (:mod:`.render`) and top-down episode
plots (:mod:`.top_down`)."""
