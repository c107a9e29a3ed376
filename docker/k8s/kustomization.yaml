# kubectl apply -k docker/k8s -n <namespace>
# Set the image your registry holds, e.g.:
#   cd docker/k8s && kustomize edit set image smoothd=registry.example.com/smoothd:0.1.0
# newTag is the project's version (CMakeLists.txt project(VERSION)), as deployment.yaml's image;
# tests/deploy/manifests_test.py checks that the two agree with it.
# servicemonitor.yaml is left out on purpose (it needs the Prometheus Operator's CRDs).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - deployment.yaml
  - service.yaml
  - hpa.yaml
  - pdb.yaml
images:
  - name: smoothd
    newTag: "0.1.0"
