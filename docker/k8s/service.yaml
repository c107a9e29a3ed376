# Headless: DNS answers with every ready pod's address, so gRPC clients balance per call
# (round_robin) instead of pinning one long-lived HTTP/2 connection to one pod, which is what a
# ClusterIP Service would give. Clients dial
#   dns:///smoothd-headless.<namespace>.svc.cluster.local:50051
# with the service config {"loadBalancingConfig":[{"round_robin":{}}]}. See docs/deploy.md.
# The metrics port is here too, for a ServiceMonitor (servicemonitor.yaml) to select by name;
# gRPC clients ignore it.
apiVersion: v1
kind: Service
metadata:
  name: smoothd-headless
  labels:
    app.kubernetes.io/name: smoothd
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: smoothd
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: grpc
    - name: metrics
      port: 9090
      targetPort: metrics
      protocol: TCP
      appProtocol: http
