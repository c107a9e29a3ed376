# kubectl apply -k docker/k8s -n <namespace>
# Set the image your registry holds, e.g.:
#   cd docker/k8s && kustomize edit set image smoothd=registry.example.com/smoothd:0.1.0
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - deployment.yaml
  - service.yaml
  - hpa.yaml
  - pdb.yaml
images:
  - name: smoothd
    newTag: latest
