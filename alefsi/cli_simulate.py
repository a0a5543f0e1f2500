"""`alefsi simulate` argument parsing (the solver issue adds the command)."""


def add_simulate_parser(sub):
    return None
