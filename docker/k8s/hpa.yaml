# Scales on CPU: smoothing is CPU-bound, and utilization is measured against the
# Deployment's CPU request (250m). Needs metrics-server in the cluster.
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
  behavior:
    scaleDown:
      # Load from batch clips comes in bursts; don't flap. One pod a minute at most, each
      # draining its calls (see deployment.yaml) before it goes.
      stabilizationWindowSeconds: 300
      policies:
        - type: Pods
          value: 1
          periodSeconds: 60
