logging: {level: debug}
control: {socket: /tmp/a.sock, group: wheel}
trace: {ring_seconds: 10}
safety: {max_plan_age_periods: 2}
