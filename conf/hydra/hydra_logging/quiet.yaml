# hydra/hydra_logging=quiet: Hydra's own process logs warnings and errors only.
version: 1
formatters:
  plain:
    (): uavfire.log.Formatter
    format: "%(message)s"
  hydra:
    format: "[HYDRA] %(message)s"
filters:
  below_warning:
    (): uavfire.log.BelowWarning
handlers:
  stdout:
    class: logging.StreamHandler
    formatter: plain
    filters: [below_warning]
    stream: ext://sys.stdout
  stderr:
    class: logging.StreamHandler
    formatter: plain
    level: WARNING
    stream: ext://sys.stderr
  hydra:
    class: logging.StreamHandler
    formatter: hydra
    stream: ext://sys.stdout
root:
  level: WARNING
  handlers: [stdout, stderr]
loggers:
  numba:
    level: WARNING
  matplotlib:
    level: WARNING
  PIL:
    level: WARNING
  fontTools:
    level: WARNING
  hydra:
    handlers: [hydra]
    propagate: false
    level: WARNING
disable_existing_loggers: false
