# hydra/job_logging=quiet: warnings and errors only (with hydra/hydra_logging=quiet, Hydra's own lines too).
version: 1
formatters:
  plain:
    (): uavfire.log.Formatter
    format: "%(message)s"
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
disable_existing_loggers: false
