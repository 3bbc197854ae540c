"""Closed chains and parallel mechanisms: loop-closure specs, K and K*, the equivalent Jacobian,
gain / loss / constraint singularities and statics (seed 000, lectures 3 to 5).

    robots/<name>.yaml (kind: closed_chain) -> closed.spec -> closed.model
        -> closed.singularities, closed.statics -> closed.codegen (provider) -> generated/

Variables are split into actuated theta (n) and passive phi (m); the m loop-closure equations
eta(theta, phi) = 0 give K = d eta / d theta (m x n) and K* = d eta / d phi (m x m). Twists are
[v; w], linear rows first.
"""
