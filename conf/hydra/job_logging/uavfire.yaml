# uavfire's job logging (uavfire/log.py config_dict mirrors it): INFO lines to stdout as plain
# text, warnings and errors to stderr ("error: ..."). hydra.verbose=true adds debug lines;
# hydra/job_logging=quiet keeps warnings and errors only.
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
disable_existing_loggers: false
