# The logging of Hydra's own process (before and around the jobs): Hydra's lines prefixed
# [HYDRA] on stdout, uavfire's sweep lines as in the jobs (conf/hydra/job_logging/uavfire.yaml).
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
  level: INFO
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
disable_existing_loggers: false
