"""Stage 2, the symbolic model: elementary-motion chains (:mod:`.chain`), the serial model
(:mod:`.serial`: frames, FK, Jacobians, J-dot) and the closed-chain model (:mod:`.closed`: eta,
K, K*, J_eq) with its numeric solver (:mod:`.closed_solve`)."""
