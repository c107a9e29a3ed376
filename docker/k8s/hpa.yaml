# Scales on CPU: smoothing is CPU-bound, and utilization is measured against the
# Deployment's CPU request (250m). Needs metrics-server in the cluster.
#
# Optionally also on calls in flight (smoothd_calls_in_flight, a Prometheus gauge): it sees
# what CPU does not, many open streams or large clips waiting for memory. Needs
# prometheus-adapter serving the custom metrics API, with a rule like
#   - seriesQuery: 'smoothd_calls_in_flight{namespace!="",pod!=""}'
#     resources: {overrides: {namespace: {resource: namespace}, pod: {resource: pod}}}
#     name: {as: "smoothd_calls_in_flight"}
#     metricsQuery: 'sum(<<.Series>>{<<.LabelMatchers>>,method=~"SmoothClip|StreamFilter"}) by (<<.GroupBy>>)'
# then uncomment the Pods metric below. The HPA takes the larger of the replica counts the
# metrics ask for. 32 is a quarter of --max_concurrent_streams (128, deployment.yaml): a pod
# past it gets company long before it refuses calls for concurrency.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: smoothd
  labels:
    app.kubernetes.io/name: smoothd
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: smoothd
  minReplicas: 2
  maxReplicas: 10
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
    # - type: Pods
    #   pods:
    #     metric:
    #       name: smoothd_calls_in_flight
    #     target:
    #       type: AverageValue
    #       averageValue: "32"
  behavior:
    scaleDown:
      # Load from batch clips comes in bursts; don't flap. One pod a minute at most, each
      # draining its calls (see deployment.yaml) before it goes.
      stabilizationWindowSeconds: 300
      policies:
        - type: Pods
          value: 1
          periodSeconds: 60
