"""owlsplan command line (work in progress)."""


def main() -> None:
    raise SystemExit("owlsplan: not yet wired")
