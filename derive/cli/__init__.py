"""Stage 7, the command line: one module per subcommand group, each with ``register(sub)``
(argparse) and handlers that call the library; :mod:`.main` assembles them."""
