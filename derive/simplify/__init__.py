"""Stage 3, simplification shared by the analyses: the trig ring of s_i, c_i (:mod:`.trig`)."""
