"""Independent pieces of one computation on every core (:mod:`contourfeed.parallel.forking`)."""
