import sys

try:
    from .cli.main import main
except KeyboardInterrupt:  # Ctrl-C while the first modules load
    print("error: interrupted (Ctrl-C) before the command got to work; run it again",
          file=sys.stderr)
    sys.exit(2)

sys.exit(main())
