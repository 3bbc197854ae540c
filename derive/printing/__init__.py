"""Stage 5, printing for people: the seeds' compact notation (s1, c23), and text, LaTeX and JSON
renderings of matrices and analysis results."""
