# For clusters running the Prometheus Operator, instead of the prometheus.io/* pod annotations
# (which only an annotation-based scrape config reads). Not in kustomization.yaml: without the
# operator's CRDs, `kubectl apply -k` would fail on it. Apply it on its own:
#   kubectl apply -f docker/k8s/servicemonitor.yaml -n <namespace>
# Your Prometheus resource's serviceMonitorSelector may require a label of its own (often
# release: <helm release>): add it under metadata.labels.
apiVersion: monitoring.coreos.com/v1
kind: ServiceMonitor
metadata:
  name: smoothd
  labels:
    app.kubernetes.io/name: smoothd
spec:
  selector:
    matchLabels:
      app.kubernetes.io/name: smoothd
  endpoints:
    - port: metrics      # service.yaml's port name (9090, --metrics_listen)
      path: /metrics
      interval: 15s
      scrapeTimeout: 10s
