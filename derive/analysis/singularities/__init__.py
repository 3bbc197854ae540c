"""Singularities: factored determinants and minors of serial Jacobians, what each factor means,
and the gain / loss / constraint conditions of closed chains."""
